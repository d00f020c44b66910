# SPDX-License-Identifier: MIT OR Apache-2.0
"""Scenarios run by driver.py inside a Blender host; each returns a dict for the JSON report
and raises on a failed check."""

import os
import sys

import bpy


def _set_props(**kw):
    props = bpy.context.scene.shgrain
    for k, v in kw.items():
        setattr(props, k, v)
    return props


def install(mod, opts):
    """Disable and re-enable: unregister removes everything register added."""
    module = mod.__name__
    assert bpy.ops.preferences.addon_disable(module=module) == {"FINISHED"}
    gone = not hasattr(bpy.types.Scene, "shgrain") and not hasattr(bpy.types, "VIEW3D_PT_shgrain_fit")
    assert bpy.ops.preferences.addon_enable(module=module) == {"FINISHED"}
    assert hasattr(bpy.context.scene, "shgrain")
    return {"unregistered": gone}


def _collection_meshes(name):
    coll = bpy.data.collections[name]
    objs = sorted(coll.objects, key=lambda o: o.name)
    return objs


def _world_arrays(mod, objs):
    meshdata = sys.modules[mod.__name__ + ".meshdata"]
    dg = bpy.context.evaluated_depsgraph_get()
    return [meshdata.object_arrays(o, dg) for o in objs]


def _run_op(op):
    """Run an operator; returns (result set, error text or None)."""
    try:
        return op(), None
    except RuntimeError as e:
        return {"CANCELLED"}, str(e)


def assembly(mod, opts):
    """Generate Assembly from a coefficient table: count, library non-overlap check, box,
    reproducibility, linked duplicates."""
    import numpy as np

    import fixtures

    native = sys.modules[mod.__name__ + "._native"]
    work = opts["work"]
    table = os.path.join(work, "grains.csv")
    fixtures.grain_table(table, 60, seed=11)
    n = int(opts.get("n", 200))
    box = float(opts.get("box", 11.0))
    out = {}

    def generate(coll, seed, **kw):
        _set_props(assembly_source="TABLE", assembly_table_path=table, grain_count=n,
                   assembly_seed=seed, box_size=(box, box, box), grain_resolution=4,
                   collection_name=coll, instancing="SEPARATE", settle=False, **kw)
        res, err = _run_op(bpy.ops.mesh.shgrain_generate_assembly)
        assert res == {"FINISHED"}, err
        return _world_arrays(mod, _collection_meshes(coll))

    a = generate("A", 5)
    out["n_objects"] = len(a)
    allpos = np.concatenate([p for p, _ in a])
    out["min_coord"] = float(allpos.min())
    out["max_coord"] = float(allpos.max())
    out["box"] = box
    count, first = native.count_overlaps(a)
    out["overlaps"] = count
    # The check is not vacuous: move grain 1 onto grain 0 and the library must see it.
    c0 = a[0][0].mean(axis=0)
    c1 = a[1][0].mean(axis=0)
    moved = [a[0], (a[1][0] - c1 + c0 + 0.1, a[1][1])] + a[2:]
    out["overlaps_after_moving_one"] = native.count_overlaps(moved)[0]
    b = generate("B", 5)
    out["same_seed_identical"] = all(
        np.array_equal(p, q) and np.array_equal(s, t) for (p, s), (q, t) in zip(a, b))
    c = generate("C", 6)
    out["other_seed_differs"] = not all(np.array_equal(p, q) for (p, _), (q, _) in zip(a, c))
    # Linked duplicates: 50 objects sharing 5 meshes.
    _set_props(assembly_source="TABLE", assembly_table_path=table, grain_count=50, assembly_seed=1,
               box_size=(10.0, 10.0, 10.0), grain_resolution=3, collection_name="L",
               instancing="LINKED", prototype_count=5)
    res, err = _run_op(bpy.ops.mesh.shgrain_generate_assembly)
    assert res == {"FINISHED"}, err
    objs = _collection_meshes("L")
    out["linked_objects"] = len(objs)
    out["linked_meshes"] = len({o.data.name for o in objs})
    out["linked_overlaps"] = native.count_overlaps(_world_arrays(mod, objs))[0]
    # Settling: 30 grains in a 6×6×10 box dropped for 48 frames stay in the box and come down.
    _set_props(assembly_source="TABLE", assembly_table_path=table, grain_count=30, assembly_seed=2,
               box_size=(6.0, 6.0, 10.0), grain_resolution=3, collection_name="S",
               instancing="SEPARATE", settle=False)
    res, err = _run_op(bpy.ops.mesh.shgrain_generate_assembly)
    assert res == {"FINISHED"}, err
    before = np.array([o.matrix_world.translation[:] for o in _collection_meshes("S")])
    ops_mod = sys.modules[mod.__name__ + ".operators"]
    ops_mod.settle(bpy.context, _collection_meshes("S"), (6.0, 6.0, 10.0), 48)
    after = np.array([o.matrix_world.translation[:] for o in _collection_meshes("S")])
    out["settle_mean_height"] = [float(before[:, 2].mean()), float(after[:, 2].mean())]
    out["settle_inside"] = bool(np.all((after[:, :2] >= 0) & (after[:, :2] <= 6.0)) and np.all(after[:, 2] >= 0))
    assert out["settle_inside"], "settled grains left the box: {}".format(after)
    assert after[:, 2].mean() < before[:, 2].mean() - 1.0, out["settle_mean_height"]
    assert bpy.context.scene.rigidbody_world is None or \
        len(bpy.context.scene.rigidbody_world.collection.objects) == 0
    # A box too small is an error report, not a crash.
    _set_props(grain_count=500, box_size=(3.0, 3.0, 3.0), collection_name="T", instancing="SEPARATE")
    res, err = _run_op(bpy.ops.mesh.shgrain_generate_assembly)
    out["too_small_box"] = {"result": sorted(res), "error": err}
    return out


def stone(mod, opts):
    """Import a scanned stone and run Fit SH on it."""
    path = opts["stone"]
    if bpy.app.version >= (4, 0, 0):
        bpy.ops.wm.stl_import(filepath=path)
    else:
        bpy.ops.import_mesh.stl(filepath=path)
    obj = bpy.context.selected_objects[0]
    bpy.context.view_layer.objects.active = obj
    n_imported = len(obj.data.polygons)
    # The raw scan, as imported: measures of all bodies; the fit of the library's outer shell.
    _set_props(lmax=int(opts.get("lmax", 20)), use_outer_shell=True, make_reconstruction=False)
    res0, err0 = _run_op(bpy.ops.mesh.shgrain_fit)
    whole = {k: obj[k] for k in ("shgrain_mesh_volume", "shgrain_mesh_area")}
    coeffs_raw = list(obj["shgrain_coeffs"]) if "shgrain_coeffs" in obj else None
    # The user's clean-up in Blender: keep the largest loose part (the outer shell).
    bpy.ops.object.mode_set(mode="EDIT")
    bpy.ops.mesh.select_all(action="SELECT")
    bpy.ops.mesh.separate(type="LOOSE")
    bpy.ops.object.mode_set(mode="OBJECT")
    parts = sorted(bpy.context.selected_objects, key=lambda o: len(o.data.polygons))
    obj = parts[-1]
    for o in parts[:-1]:
        bpy.data.objects.remove(o)
    obj.select_set(True)
    bpy.context.view_layer.objects.active = obj
    _set_props(lmax=int(opts.get("lmax", 20)), use_outer_shell=False, make_reconstruction=True,
               reconstruction_resolution=8)
    res, err = _run_op(bpy.ops.mesh.shgrain_fit)
    rec = [o for o in bpy.data.objects if o.get("shgrain_source") == obj.name]
    native = sys.modules[mod.__name__ + "._native"]
    try:
        native.require("shg_fit_mesh")
        fit_in_abi = True
    except native.MissingFunction:
        fit_in_abi = False
    return {
        "whole_scan": {"result": sorted(res0), "error": err0, "n_triangles": n_imported,
                       "properties": whole, "coeffs": coeffs_raw},
        "parts": len(parts),
        "fit": {"result": sorted(res), "error": err},
        "fit_in_abi": fit_in_abi,
        "coeffs": list(obj["shgrain_coeffs"]) if "shgrain_coeffs" in obj else None,
        "reconstruction_triangles": len(rec[0].data.polygons) if rec else 0,
        "n_triangles": len(obj.data.polygons),
        "properties": {k: obj[k] for k in obj.keys() if k.startswith("shgrain_") and isinstance(obj[k], float)},
    }
