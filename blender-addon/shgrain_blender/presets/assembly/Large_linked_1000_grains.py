import bpy
shgrain = bpy.context.scene.shgrain

shgrain.grain_count = 1000
shgrain.box_size = (3.0, 3.0, 3.0)
shgrain.box_fit = 'GROW'
shgrain.grain_resolution = 5
shgrain.instancing = 'LINKED'
shgrain.prototype_count = 20
shgrain.settle = False
shgrain.settle_frames = 120
shgrain.settle_margin = 0.02
shgrain.keep_rigid_body = False
