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


def _float_props(obj):
    return {k: obj[k] for k in obj.keys() if k.startswith("shgrain_") and isinstance(obj[k], float)}


class _Recorder:
    """Stands in for a panel's ``layout``: records every label text (no UI in background mode)
    and the sub-layouts made from it (``children``, each with its ``enabled``)."""

    def __init__(self, texts):
        self.texts = texts
        self.enabled = True
        self.children = []

    def __getattr__(self, name):
        def sub(*args, **kw):
            if name == "label":
                self.texts.append(kw.get("text", ""))
            child = _Recorder(self.texts)
            self.children.append(child)
            return child
        return sub


def _panel_text(mod, panel, with_layout=False):
    """The labels the panel ``panel`` draws for the active object (and the recorder, whose
    ``enabled`` says whether the panel's body is greyed)."""
    texts = []
    cls = getattr(sys.modules[mod.__name__ + ".ui"], panel)
    rec = _Recorder(texts)
    fake = type("P", (), {"layout": rec, "body": cls.body})()
    cls.draw(fake, bpy.context)
    return (texts, rec) if with_layout else texts


def _import_stl(path):
    if bpy.app.version >= (4, 0, 0):
        bpy.ops.wm.stl_import(filepath=path)
    else:
        bpy.ops.import_mesh.stl(filepath=path)
    return bpy.context.selected_objects[0]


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
    out["settle_check"] = ops_mod.settle(bpy.context, _collection_meshes("S"), (6.0, 6.0, 10.0), 48)
    out["settle_rigid_bodies_left"] = sum(o.rigid_body is not None for o in _collection_meshes("S"))
    out["settle_walls_left"] = sum(o.name.startswith("shgrain wall") for o in bpy.data.objects)
    after = np.array([o.matrix_world.translation[:] for o in _collection_meshes("S")])
    out["settle_mean_height"] = [float(before[:, 2].mean()), float(after[:, 2].mean())]
    out["settle_inside"] = bool(np.all((after[:, :2] >= 0) & (after[:, :2] <= 6.0)) and np.all(after[:, 2] >= 0))
    assert out["settle_inside"], "settled grains left the box: {}".format(after)
    assert after[:, 2].mean() < before[:, 2].mean() - 1.0, out["settle_mean_height"]
    assert bpy.context.scene.rigidbody_world is None or \
        len(bpy.context.scene.rigidbody_world.collection.objects) == 0
    # A box too small is an error report, not a crash.
    _set_props(grain_count=500, box_size=(3.0, 3.0, 3.0), box_fit="FIXED", collection_name="T",
               instancing="SEPARATE")
    res, err = _run_op(bpy.ops.mesh.shgrain_generate_assembly)
    out["too_small_box"] = {"result": sorted(res), "error": err}
    return out


def stone(mod, opts):
    """Import a scanned stone and run Fit SH on it."""
    obj = _import_stl(opts["stone"])
    bpy.context.view_layer.objects.active = obj
    n_imported = len(obj.data.polygons)
    # The raw scan, as imported: measures of all bodies; the fit of the library's outer shell.
    _set_props(lmax=int(opts.get("lmax", 20)), use_outer_shell=True, make_reconstruction=False)
    res0, err0 = _run_op(bpy.ops.mesh.shgrain_fit)
    whole = _float_props(obj)
    panel = _panel_text(mod, "VIEW3D_PT_shgrain_fit")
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
                       "properties": whole, "coeffs": coeffs_raw, "panel": panel},
        "parts": len(parts),
        "fit": {"result": sorted(res), "error": err},
        "fit_in_abi": fit_in_abi,
        "coeffs": list(obj["shgrain_coeffs"]) if "shgrain_coeffs" in obj else None,
        "reconstruction_triangles": len(rec[0].data.polygons) if rec else 0,
        "n_triangles": len(obj.data.polygons),
        "properties": _float_props(obj),
    }


def population(mod, opts):
    """Fit Population from the selected grains (imported meshes fitted by Fit SH) and from a
    coefficient file; the models are written where the user said, never in the add-on folder."""
    work = opts["work"]
    meshes = sorted(f for f in os.listdir(opts["meshes"]) if f.endswith(".stl"))
    bpy.ops.object.select_all(action="DESELECT")
    objs = []
    for f in meshes:
        objs.append(_import_stl(os.path.join(opts["meshes"], f)))
    for o in objs:
        o.select_set(True)
    bpy.context.view_layer.objects.active = objs[0]
    _set_props(lmax=int(opts["lmax"]), use_outer_shell=True, make_reconstruction=False, describe_repr="NONE")
    res, err = _run_op(bpy.ops.mesh.shgrain_fit)
    assert res == {"FINISHED"}, err
    out = {"n_grains": len(objs)}
    selected = os.path.join(work, "models", "selected.json")
    _set_props(population_source="SELECTED", model_kind="kde", model_reduction="VARIANCE", model_variance=0.99,
               model_clusters="none", model_size="independent", model_seed=0, model_output_path=selected)
    res, err = _run_op(bpy.ops.mesh.shgrain_fit_population)
    out["selected"] = {"result": sorted(res), "error": err, "path": selected}
    from_file = os.path.join(work, "models", "file.json")
    _set_props(population_source="FILE", coefficients_path=opts["csv"], model_kind="gaussian",
               model_reduction="COUNT", model_components=2, model_clusters="N", model_cluster_count=2,
               model_size="joint", model_seed=3, model_output_path=from_file)
    res, err = _run_op(bpy.ops.mesh.shgrain_fit_population)
    out["file"] = {"result": sorted(res), "error": err, "path": from_file}
    # Never inside the add-on's folder; a missing input file is a report, not a crash.
    inside = os.path.join(os.path.dirname(mod.__file__), "model.json")
    _set_props(model_output_path=inside)
    res, err = _run_op(bpy.ops.mesh.shgrain_fit_population)
    out["inside_addon"] = {"result": sorted(res), "error": err, "written": os.path.exists(inside)}
    _set_props(coefficients_path=os.path.join(work, "no-such.csv"), model_output_path=from_file + ".x")
    res, err = _run_op(bpy.ops.mesh.shgrain_fit_population)
    out["missing_input"] = {"result": sorted(res), "error": err}
    return out


def model_assembly(mod, opts):
    """Generate Assembly from a model file: the grains are `shgrain sample`'s, placed without
    overlap in the box; then Export for DEM of a smaller linked assembly."""
    import numpy as np

    native = sys.modules[mod.__name__ + "._native"]
    n, seed, box = int(opts["n"]), int(opts["seed"]), float(opts["box"])
    out = {}

    def generate(coll, s, count, **kw):
        _set_props(assembly_source="MODEL", model_path=opts["model"], grain_count=count, assembly_seed=s,
                   box_size=(box, box, box), grain_resolution=4, collection_name=coll, settle=False, **kw)
        res, err = _run_op(bpy.ops.mesh.shgrain_generate_assembly)
        assert res == {"FINISHED"}, err
        return _collection_meshes(coll)

    objs = generate("M", seed, n, instancing="SEPARATE")
    arrays = _world_arrays(mod, objs)
    out["n_objects"] = len(objs)
    out["coeffs"] = [list(o["shgrain_coeffs"]) for o in objs]
    allpos = np.concatenate([p for p, _ in arrays])
    out["min_coord"], out["max_coord"] = float(allpos.min()), float(allpos.max())
    out["overlaps"] = native.count_overlaps(arrays)[0]
    again = _world_arrays(mod, generate("M2", seed, n, instancing="SEPARATE"))
    out["same_seed_identical"] = all(np.array_equal(p, q) and np.array_equal(s, t)
                                     for (p, s), (q, t) in zip(arrays, again))
    # Export for DEM: a linked assembly (k grains sharing p meshes: p clump templates).
    k, p = int(opts["dem_n"]), int(opts["dem_templates"])
    dem = generate("D", seed + 1, k, instancing="LINKED", prototype_count=p)
    out["dem"] = {}
    for fmt in opts["formats"].split(","):
        folder = os.path.join(opts["work"], "dem-" + fmt)
        _set_props(collection_name="D", dem_format=fmt, dem_spheres=6, dem_voxels=24, dem_steps=int(opts["steps"]),
                   dem_output_dir=folder)
        res, err = _run_op(bpy.ops.mesh.shgrain_export_dem)
        out["dem"][fmt] = {"result": sorted(res), "error": err, "dir": folder}
    # The spheres of each placed grain in world coordinates, as Blender holds the grain: the
    # clump of its mesh (computed again, deterministic) mapped by its world matrix.
    dg = bpy.context.evaluated_depsgraph_get()
    meshdata = sys.modules[mod.__name__ + ".meshdata"]
    world = []
    for o in sorted(dem, key=lambda o: o.name):
        pos, tri = meshdata.object_arrays(o, dg, world=False)
        s = native.Clump.of_mesh(pos, tri, 6, 24).spheres()
        m = np.array(o.matrix_world)
        world.append([list(c @ m[:3, :3].T + m[:3, 3]) + [float(r)] for c, r in zip(s[:, :3], s[:, 3])])
    out["dem_world_spheres"] = world
    out["dem_box"] = box
    # A collection that is not an assembly is a report, not a crash.
    _set_props(collection_name="no such collection")
    res, err = _run_op(bpy.ops.mesh.shgrain_export_dem)
    out["dem_missing"] = {"result": sorted(res), "error": err}
    return out


def real_scale(mod, opts):
    """Generate Assembly of 200 stones in metres from a model of the shared stones, settled
    with the default 120 frames; the library's overlap test and the floor check afterwards."""
    import time

    import numpy as np

    native = sys.modules[mod.__name__ + "._native"]
    assembly = sys.modules[mod.__name__ + ".assembly"]
    n = int(opts.get("n", 200))
    side = float(opts.get("box", 1.6))
    t0 = time.time()
    res, err = _run_op(lambda: bpy.ops.mesh.shgrain_generate_assembly(
        assembly_source="MODEL", model_path=opts["model"], grain_count=n, assembly_seed=int(opts.get("seed", 1)),
        box_size=(side, side, side), box_fit="GROW", grain_resolution=int(opts.get("resolution", 6)),
        instancing="SEPARATE", collection_name="R", settle=True, settle_frames=int(opts.get("frames", 120))))
    seconds = time.time() - t0
    assert res == {"FINISHED"}, err
    coll = bpy.data.collections["R"]
    objs = _collection_meshes("R")
    arrays = _world_arrays(mod, objs)
    count, first = native.count_overlaps(arrays)
    volumes = np.array([native.mesh_measures(p, t)["volume"] for p, t in arrays])
    d = np.cbrt(6 * volumes / np.pi)
    radii = np.array([o["shgrain_bounding_radius"] for o in objs])
    centres = np.array([o.matrix_world.translation[:] for o in objs])
    box = list(coll["shgrain_box"])
    return {
        "n_objects": len(objs),
        "seconds": seconds,
        "overlaps": count,
        "first_pair": list(first) if first else None,
        "lowest": float(min(p[:, 2].min() for p, _ in arrays)),
        "highest": float(max(p[:, 2].max() for p, _ in arrays)),
        "mean_size": float(d.mean()),
        "mean_bounding_radius": float(radii.mean()),
        "mean_centre_height": float(centres[:, 2].mean()),
        "outside": int(np.sum(np.any((centres[:, :2] < 0) | (centres[:, :2] > np.array(box[:2])), axis=1))),
        "box": box,
        "collection": {k: coll[k] for k in coll.keys() if k.startswith("shgrain_settle_")},
        "invalid_draws": coll["shgrain_invalid_draws"],
        "rigid_bodies_left": sum(o.rigid_body is not None for o in objs),
        "rigid_world": bpy.context.scene.rigidbody_world is not None,
        "walls_left": sum(o.name.startswith("shgrain wall") for o in bpy.data.objects),
        "floor_tolerance": assembly.FLOOR_TOLERANCE,
    }


def invalid_draw(mod, opts):
    """A coefficient table with invalid grains (r < 0 somewhere): the assembly skips them,
    replaces them by the next draws and says how many it skipped."""
    import numpy as np

    import fixtures

    native = sys.modules[mod.__name__ + "._native"]
    table = os.path.join(opts["work"], "with-invalid.csv")
    values = fixtures.grain_table(table, 20, seed=4)
    # Rows 3 and 11: c(1,0) = 3·radius puts r(θ=π) = R − 3R·√(3/4π) < 0 on the -z side.
    bad = [3, 11]
    for k in bad:
        values[k, 2] = 3.0 * values[k, 0] / np.sqrt(4 * np.pi)
    with open(table, "w") as f:
        f.write("name," + ",".join("c{}".format(i) for i in range(values.shape[1])) + "\n")
        for k, row in enumerate(values):
            f.write("grain-{:04d},".format(k) + ",".join(repr(float(v)) for v in row) + "\n")
    refused = []
    for k in bad:
        try:
            native.reconstruct(values[k], 4)
            refused.append(False)
        except (native.ShgrainError, ValueError):
            refused.append(True)
    res, err = _run_op(lambda: bpy.ops.mesh.shgrain_generate_assembly(
        assembly_source="TABLE", assembly_table_path=table, grain_count=20, assembly_seed=3, box_size=(9.0, 9.0, 9.0),
        box_fit="FIXED", grain_resolution=4, instancing="SEPARATE", collection_name="I", settle=False))
    objs = _collection_meshes("I") if "I" in bpy.data.collections else []
    bad_rows = [list(values[k]) for k in bad]
    return {
        "library_refuses_bad_rows": refused,
        "result": sorted(res), "error": err,
        "n_objects": len(objs),
        "invalid_draws": bpy.data.collections["I"]["shgrain_invalid_draws"] if objs else None,
        "bad_rows_used": sum(list(o["shgrain_coeffs"]) in bad_rows for o in objs),
        "overlaps": native.count_overlaps(_world_arrays(mod, objs))[0] if objs else None,
    }


def operator_properties(mod, opts):
    """The operators run with explicit properties (Python calls), the scene's settings fill the
    rest; lmax range from the library; presets; progress; units; panels in Edit Mode; paths of
    an unsaved .blend."""
    import json

    import fixtures

    native = sys.modules[mod.__name__ + "._native"]
    progress = sys.modules[mod.__name__ + ".progress"]
    ui = sys.modules[mod.__name__ + ".ui"]
    work = opts["work"]
    table = os.path.join(work, "grains.csv")
    fixtures.grain_table(table, 30, seed=8)
    out = {}
    scene = bpy.context.scene
    # The scene's settings differ from the explicit ones: the explicit ones must win.
    _set_props(grain_count=7, collection_name="scene default", assembly_source="MODEL",
               model_path="/nonexistent/model.json", lmax=20)
    del progress.LOG[:]
    res, err = _run_op(lambda: bpy.ops.mesh.shgrain_generate_assembly(
        assembly_source="TABLE", assembly_table_path=table, grain_count=30, assembly_seed=2, box_size=(8.0, 8.0, 8.0),
        grain_resolution=3, collection_name="P", settle=True, settle_frames=12))
    out["generate"] = {"result": sorted(res), "error": err}
    out["generated"] = len(_collection_meshes("P")) if "P" in bpy.data.collections else 0
    out["scene_grain_count_after"] = scene.shgrain.grain_count
    out["progress_labels"] = sorted({label for label, _, _ in progress.LOG})
    out["settle_progress"] = [list(x) for x in progress.LOG if x[0] == "Settle"]
    # Fit SH with an explicit lmax on one generated grain; the library's lmax range.
    obj = _collection_meshes("P")[0]
    bpy.ops.object.select_all(action="DESELECT")
    obj.select_set(True)
    bpy.context.view_layer.objects.active = obj
    res, err = _run_op(lambda: bpy.ops.mesh.shgrain_fit(lmax=6, describe_repr="NONE", use_outer_shell=False))
    out["fit"] = {"result": sorted(res), "error": err, "lmax": obj.get("shgrain_lmax"),
                  "n_coeffs": len(obj["shgrain_coeffs"]) if "shgrain_coeffs" in obj else 0}
    out["library_lmax_max"] = native.lmax_max()
    out["scene_lmax_hard_max"] = scene.shgrain.bl_rna.properties["lmax"].hard_max
    out["operator_lmax_hard_max"] = bpy.ops.mesh.shgrain_fit.get_rna_type().properties["lmax"].hard_max
    # Units: a scene in millimetres; Fit Population from the selection and Export for DEM record it.
    scene.unit_settings.system = "METRIC"
    scene.unit_settings.scale_length = 0.001
    scene.unit_settings.length_unit = "MILLIMETERS"
    for o in _collection_meshes("P"):
        o.select_set(True)
    res, err = _run_op(lambda: bpy.ops.mesh.shgrain_fit(lmax=4, describe_repr="NONE", use_outer_shell=False))
    assert res == {"FINISHED"}, err
    model = os.path.join(work, "mm-model.json")
    res, err = _run_op(lambda: bpy.ops.mesh.shgrain_fit_population(
        population_source="SELECTED", model_kind="gaussian", model_reduction="COUNT", model_components=2,
        model_output_path=model))
    out["population"] = {"result": sorted(res), "error": err, "path": model}
    with open(model) as f:
        out["model_unit"] = json.load(f).get("blender_length_unit")
    out["object_unit"] = [obj.get("shgrain_metres_per_unit"), obj.get("shgrain_length_unit")]
    dem = os.path.join(work, "dem-mm")
    res, err = _run_op(lambda: bpy.ops.mesh.shgrain_export_dem(
        collection_name="P", dem_format="yade", dem_spheres=4, dem_voxels=16, dem_steps=10, dem_output_dir=dem))
    out["export"] = {"result": sorted(res), "error": err, "dir": dem}
    with open(os.path.join(dem, "shgrain-units.json")) as f:
        out["dem_unit"] = json.load(f)
    out["box_blender_units"] = list(bpy.data.collections["P"]["shgrain_box"])
    scene.unit_settings.scale_length = 1.0
    # Paths relative to an unsaved .blend are refused, not written to the working directory.
    res, err = _run_op(lambda: bpy.ops.mesh.shgrain_export_dem(collection_name="P", dem_output_dir="//dem"))
    out["unsaved_relative"] = {"result": sorted(res), "error": err, "written": os.path.exists(os.path.join(os.getcwd(), "dem"))}
    # A bundled preset sets the scene's assembly settings.
    preset = os.path.join(ui.BUNDLED_PRESETS, "Stones_in_metres.py")
    res = bpy.ops.script.execute_preset(filepath=preset, menu_idname="SHGRAIN_MT_assembly_presets")
    p = scene.shgrain
    out["preset"] = {"result": sorted(res), "grain_count": p.grain_count, "box": list(p.box_size), "settle": p.settle,
                     "files": sorted(os.listdir(ui.BUNDLED_PRESETS))}
    # Panels in Edit Mode: shown, greyed.
    bpy.ops.object.mode_set(mode="EDIT")
    texts, rec = _panel_text(mod, "VIEW3D_PT_shgrain_assembly", with_layout=True)
    # The mixin draws a label, then a greyed column holding the panel's body.
    body = rec.children[1] if len(rec.children) > 1 else rec
    out["edit_mode"] = {"poll": ui.VIEW3D_PT_shgrain_assembly.poll(bpy.context), "enabled": body.enabled,
                        "body_drawn": len(body.children) >= 2,
                        "texts": texts[:2], "operator_poll": bpy.ops.mesh.shgrain_generate_assembly.poll()}
    bpy.ops.object.mode_set(mode="OBJECT")
    return out
