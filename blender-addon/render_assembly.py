# SPDX-License-Identifier: MIT OR Apache-2.0
"""Render a settled assembly of grains made by the add-on (Cycles, headless).

    SHGRAIN_LIB=target/release/libshgrain.so HOME=$(mktemp -d) \\
    blender -b --factory-startup --python-exit-code 1 --python blender-addon/render_assembly.py -- \\
        --out docs/img/assembly.png [--n 250] [--frames 100] [--seed 3] [--table virtual.csv] \\
        [--model model.json] [--box 16x16x12] [--samples 16] [--size 640x400]

Grains come from ``--model`` (sampled by the library),
else from ``--table`` (a coefficient table such as ``shgrain sample``'s virtual.csv), else
from the test fixture table of blender-addon/tests/fixtures.py. They are placed without
overlap in a box (``--box``, in Blender units = metres here; raised to fit when too small) by
Generate Assembly, settled with rigid-body physics, checked (the library's overlap test and the
floor check, printed), and rendered with Cycles on the CPU without a denoiser (Debian's 3.4
has none that works). The camera is placed relative to the box.
Runs the add-on from this source tree (registers it directly; writes nothing in it).
"""

import math
import os
import sys
import tempfile
import time

sys.dont_write_bytecode = True  # never write into the add-on folder
HERE = os.path.dirname(os.path.abspath(__file__))
sys.path.insert(0, HERE)
sys.path.insert(0, os.path.join(HERE, "tests"))

import bpy  # noqa: E402


def args():
    argv = sys.argv[sys.argv.index("--") + 1:] if "--" in sys.argv else sys.argv[1:]
    o = {"n": "250", "frames": "100", "seed": "3", "samples": "16", "size": "640x400"}
    for k, v in zip(argv[::2], argv[1::2]):
        o[k.lstrip("-")] = v
    return o


def main():
    o = args()
    bpy.ops.wm.read_factory_settings(use_empty=True)
    import shgrain_blender

    shgrain_blender.register()
    import fixtures

    scene = bpy.context.scene
    props = scene.shgrain
    n = int(o["n"])
    if "model" in o:
        props.assembly_source, props.model_path = "MODEL", o["model"]
    else:
        table = o.get("table")
        if table is None:
            table = os.path.join(tempfile.mkdtemp(), "grains.csv")
            fixtures.grain_table(table, 80, seed=int(o["seed"]), amp=0.12)
        props.assembly_source, props.assembly_table_path = "TABLE", table
    box = tuple(float(v) for v in o.get("box", "16x16x12").split("x"))
    props.grain_count = n
    props.assembly_seed = int(o["seed"])
    props.box_size = box
    props.grain_resolution = 6
    props.collection_name = "assembly"
    props.settle = True
    props.settle_frames = int(o["frames"])
    t = time.time()
    res = bpy.ops.mesh.shgrain_generate_assembly()
    assert res == {"FINISHED"}, res
    print("generated and settled {} grains in {:.1f} s".format(n, time.time() - t))
    coll = bpy.data.collections["assembly"]
    grains = list(coll.objects)
    assert len(grains) == n
    box = tuple(coll["shgrain_box"])
    print("check after settling (library): {} overlapping pairs, lowest vertex {:.4g} (tolerance -{:.4g}), "
          "{} outside; margin {:.4g}, {} substeps; {} invalid draws skipped".format(
              coll["shgrain_settle_overlaps"], coll["shgrain_settle_lowest"], coll["shgrain_settle_tolerance"],
              coll["shgrain_settle_outside"], coll["shgrain_settle_margin"], coll["shgrain_settle_substeps"],
              coll["shgrain_invalid_draws"]))
    import numpy as np

    c = np.array([g.matrix_world.translation[:] for g in grains])
    inside = np.all((c >= 0) & (c <= np.array(box)), axis=1)
    print("centres after settling: min {} max {}; {} of {} inside the box; mean height {:.2f}".format(
        c.min(axis=0).round(2), c.max(axis=0).round(2), int(inside.sum()), n, c[:, 2].mean()))

    # Look: one material, colour varied per grain by Object Info > Random.
    mat = bpy.data.materials.new("grain")
    mat.use_nodes = True
    nt = mat.node_tree
    bsdf = nt.nodes["Principled BSDF"]
    info = nt.nodes.new("ShaderNodeObjectInfo")
    ramp = nt.nodes.new("ShaderNodeValToRGB")
    ramp.color_ramp.elements[0].color = (0.16, 0.09, 0.05, 1)
    ramp.color_ramp.elements[1].color = (0.55, 0.45, 0.32, 1)
    nt.links.new(info.outputs["Random"], ramp.inputs["Fac"])
    nt.links.new(ramp.outputs["Color"], bsdf.inputs["Base Color"])
    bsdf.inputs["Roughness"].default_value = 0.8
    for g in grains:
        g.data.materials.clear()
        g.data.materials.append(mat)
        g.data.polygons.foreach_set("use_smooth", [True] * len(g.data.polygons))
        g.data.update()

    s = box[0] / 16.0  # the camera and lights were set for a 16-wide box
    bpy.ops.mesh.primitive_plane_add(size=200 * s, location=(box[0] / 2, box[1] / 2, 0))
    floor = bpy.context.active_object
    fm = bpy.data.materials.new("floor")
    fm.use_nodes = True
    fm.node_tree.nodes["Principled BSDF"].inputs["Base Color"].default_value = (0.2, 0.22, 0.25, 1)
    floor.data.materials.append(fm)

    cam_data = bpy.data.cameras.new("camera")
    cam = bpy.data.objects.new("camera", cam_data)
    scene.collection.objects.link(cam)
    target = (box[0] / 2, box[1] / 2, 1.0 * s)
    cam.location = (box[0] / 2 + 17 * s, box[1] / 2 - 17 * s, 17 * s)
    cam_data.clip_start, cam_data.clip_end = 0.01 * s, 1000 * s
    d = [target[i] - cam.location[i] for i in range(3)]
    cam.rotation_euler = (math.atan2(math.hypot(d[0], d[1]), -d[2]), 0, math.atan2(d[1], d[0]) - math.pi / 2)
    scene.camera = cam
    sun_data = bpy.data.lights.new("sun", "SUN")
    sun_data.energy = 4.0
    sun = bpy.data.objects.new("sun", sun_data)
    sun.rotation_euler = (0.7, 0.2, 0.9)
    scene.collection.objects.link(sun)
    if scene.world is None:
        scene.world = bpy.data.worlds.new("world")
    scene.world.use_nodes = True
    scene.world.node_tree.nodes["Background"].inputs["Strength"].default_value = 0.4

    scene.render.engine = "CYCLES"
    scene.cycles.device = "CPU"
    scene.cycles.samples = int(o["samples"])
    if hasattr(scene.cycles, "use_denoising"):
        scene.cycles.use_denoising = False
    w, h = (int(v) for v in o["size"].split("x"))
    scene.render.resolution_x, scene.render.resolution_y = w, h
    scene.render.resolution_percentage = 100
    scene.render.image_settings.file_format = "PNG"
    scene.render.image_settings.color_mode = "RGB"
    scene.render.image_settings.compression = 90
    scene.render.filepath = os.path.abspath(o["out"])
    t = time.time()
    bpy.ops.render.render(write_still=True)
    print("rendered {} in {:.1f} s".format(scene.render.filepath, time.time() - t))
    shgrain_blender.unregister()


main()
