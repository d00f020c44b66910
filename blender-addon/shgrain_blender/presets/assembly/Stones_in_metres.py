import bpy
shgrain = bpy.context.scene.shgrain

shgrain.grain_count = 200
shgrain.box_size = (1.6, 1.6, 1.6)
shgrain.box_fit = 'GROW'
shgrain.grain_resolution = 6
shgrain.instancing = 'SEPARATE'
shgrain.prototype_count = 20
shgrain.settle = True
shgrain.settle_frames = 120
shgrain.settle_margin = 0.02
shgrain.keep_rigid_body = False
