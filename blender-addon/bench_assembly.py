# SPDX-License-Identifier: MIT OR Apache-2.0
"""Benchmark: Generate Assembly of N grains (reconstruct, orient, place without overlap,
library non-overlap check, build the Blender objects) in background mode.

    SHGRAIN_LIB=target/release/libshgrain.so HOME=$(mktemp -d) \\
    blender -b --factory-startup --python-exit-code 1 --python blender-addon/bench_assembly.py -- \\
        [--n 1000] [--res 4] [--repeat 3]

(or the same with ``/opt/shgrain-venvs/bpy/bin/python blender-addon/bench_assembly.py …``).
Grains come from the fixture table of tests/fixtures.py (lmax 3); prints one line per run
and the best time.
"""

import os
import sys
import tempfile
import time

sys.dont_write_bytecode = True  # never write into the add-on folder
HERE = os.path.dirname(os.path.abspath(__file__))
sys.path.insert(0, HERE)
sys.path.insert(0, os.path.join(HERE, "tests"))

import bpy  # noqa: E402


def main():
    argv = sys.argv[sys.argv.index("--") + 1:] if "--" in sys.argv else sys.argv[1:]
    o = {"n": "1000", "res": "4", "repeat": "3"}
    for k, v in zip(argv[::2], argv[1::2]):
        o[k.lstrip("-")] = v
    bpy.ops.wm.read_factory_settings(use_empty=True)
    import fixtures
    import shgrain_blender

    shgrain_blender.register()
    table = os.path.join(tempfile.mkdtemp(), "grains.csv")
    fixtures.grain_table(table, 200, seed=1)
    n = int(o["n"])
    side = 2.4 * n ** (1 / 3)  # bounding balls fill about a quarter of the box
    props = bpy.context.scene.shgrain
    props.assembly_source, props.assembly_table_path = "TABLE", table
    props.grain_count, props.grain_resolution = n, int(o["res"])
    props.box_size = (side, side, side)
    times = []
    for k in range(int(o["repeat"])):
        props.collection_name = "bench {}".format(k)
        props.assembly_seed = k
        t, c = time.perf_counter(), time.process_time()
        res = bpy.ops.mesh.shgrain_generate_assembly()
        dt, dc = time.perf_counter() - t, time.process_time() - c
        assert res == {"FINISHED"}, res
        assert len(bpy.data.collections[props.collection_name].objects) == n
        times.append((dt, dc))
        print("run {}: {} grains ({} triangles each) in {:.2f} s wall, {:.2f} s CPU".format(
            k, n, 20 * int(o["res"]) ** 2, dt, dc))
    best = min(times)
    print("BEST {:.2f} s wall ({:.2f} s CPU) for {} grains, Blender {}".format(
        best[0], best[1], n, bpy.app.version_string))


main()
