# SPDX-License-Identifier: MIT OR Apache-2.0
"""Benchmark: Generate Assembly of N grains (reconstruct, orient, place without overlap,
library non-overlap check, build the Blender objects) in background mode.

    SHGRAIN_LIB=target/release/libshgrain.so HOME=$(mktemp -d) \\
    blender -b --factory-startup --python-exit-code 1 --python blender-addon/bench_assembly.py -- \\
        [--n 1000] [--res 4] [--repeat 3] [--source model|table]

(or the same with ``/opt/shgrain-venvs/bpy/bin/python blender-addon/bench_assembly.py …``).
With ``--source model`` (the default) Fit Population fits a KDE model to the fixture table of
tests/fixtures.py (200 grains, lmax 3) and Generate Assembly samples the grains from that
model file (sizes from the model); with ``--source table`` it draws rows of the table itself.
Prints one line per run and the best time.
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
    o = {"n": "1000", "res": "4", "repeat": "3", "source": "model"}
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
    if o["source"] == "model":
        props.population_source, props.coefficients_path = "FILE", table
        props.model_kind, props.model_output_path = "kde", table[:-4] + "-model.json"
        assert bpy.ops.mesh.shgrain_fit_population() == {"FINISHED"}
        props.assembly_source, props.model_path = "MODEL", props.model_output_path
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
        print("run {}: {} grains from the {} ({} triangles each) in {:.2f} s wall, {:.2f} s CPU".format(
            k, n, o["source"], 20 * int(o["res"]) ** 2, dt, dc))
    best = min(times)
    print("BEST {:.2f} s wall ({:.2f} s CPU) for {} grains, Blender {}".format(
        best[0], best[1], n, bpy.app.version_string))


main()
