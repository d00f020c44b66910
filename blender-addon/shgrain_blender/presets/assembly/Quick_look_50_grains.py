import bpy
shgrain = bpy.context.scene.shgrain

shgrain.grain_count = 50
shgrain.box_size = (1.0, 1.0, 1.0)
shgrain.box_fit = 'GROW'
shgrain.grain_resolution = 4
shgrain.instancing = 'SEPARATE'
shgrain.prototype_count = 20
shgrain.settle = False
shgrain.settle_frames = 60
shgrain.settle_margin = 0.02
shgrain.keep_rigid_body = False
