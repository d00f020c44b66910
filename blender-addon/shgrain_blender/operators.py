# SPDX-License-Identifier: MIT OR Apache-2.0
"""Operators (``MESH_OT_shgrain_*``) and the scene settings they read.

Every operator catches library errors and reports them with ``self.report({'ERROR'}, ...)``:
nothing a user does here may raise out of ``execute`` or crash Blender. All numerical work is
done by libshgrain through :mod:`._native`; this module only moves data in and out of Blender.
"""

import os

import bpy
import numpy as np
from bpy.types import Operator

from . import _native, assembly, meshdata, placement, settings, units
from .progress import Progress

#: Custom-property prefix of everything the add-on stores on objects.
PREFIX = "shgrain_"


def _addon_dir():
    return os.path.dirname(os.path.abspath(__file__))


def input_path(path, what):
    """The absolute form of a user-chosen input ``path`` (``//`` = beside the .blend); a
    missing file is a ``ValueError`` naming it."""
    if path.startswith("//") and not bpy.data.filepath:
        raise ValueError("the {} path {!r} is relative to the .blend, which is not saved: save the .blend "
                         "or choose an absolute path".format(what, path))
    p = bpy.path.abspath(path)
    if not p or not os.path.isfile(p):
        raise ValueError("{} file {!r} does not exist".format(what, path))
    return p


def output_path(path, what):
    """The absolute form of a user-chosen output ``path``: beside the saved .blend (``//``) or
    where the user chose. Refuses empty paths, ``//`` paths of an unsaved .blend (they would
    land in whatever folder Blender was started from) and paths inside the add-on's own folder
    (which an update or uninstall would delete)."""
    if not path:
        raise ValueError("choose a file for the {}".format(what))
    if path.startswith("//") and not bpy.data.filepath:
        raise ValueError("the {} path {!r} is relative to the .blend, which is not saved: save the .blend "
                         "or choose a folder".format(what, path))
    p = os.path.realpath(bpy.path.abspath(path))
    here = os.path.realpath(_addon_dir())
    if p == here or p.startswith(here + os.sep):
        raise ValueError("the {} may not be written inside the add-on folder ({})".format(what, here))
    return p


def _selected_meshes(context):
    return [o for o in context.selected_objects if o.type == "MESH"]


#: The representations each choice of ``describe_repr`` describes.
DESCRIBE = {"BOTH": ("mesh", "sh"), "MESH": ("mesh",), "SH": ("sh",), "NONE": ()}


def descriptor_key(rep, column):
    """The custom property of descriptor ``column`` (``shgrain describe``'s name) of ``rep``."""
    return "{}{}_{}".format(PREFIX, rep, column)


def _clear_descriptors(obj):
    """Remove the descriptors of an earlier fit (another representation may not be recomputed)."""
    for rep in _native.REPRESENTATIONS:
        for col in _native.descriptor_columns():
            obj.pop(descriptor_key(rep, col), None)


def _store_fit(obj, fit, lmax, lanczos):
    for name, value in fit.descriptors.items():
        obj[PREFIX + name] = float(value)
    obj[PREFIX + "coeffs"] = [float(v) for v in fit.coeffs]
    obj[PREFIX + "lmax"] = int(lmax)
    obj[PREFIX + "lanczos"] = -1 if lanczos is None else int(lanczos)
    obj[PREFIX + "centroid"] = [float(v) for v in fit.centroid]
    obj[PREFIX + "rotation"] = [float(v) for v in np.asarray(fit.rotation).ravel()]


def frame_matrix(rotation, centroid):
    """World matrix of a shape given in a principal frame (rows of ``rotation`` = axes)."""
    m = np.eye(4)
    m[:3, :3] = np.asarray(rotation, dtype=np.float64).reshape(3, 3).T
    m[:3, 3] = centroid
    return m


class MESH_OT_shgrain_fit(Operator):
    """Fit spherical harmonics to the selected mesh objects and store their descriptors"""

    bl_idname = "mesh.shgrain_fit"
    bl_label = "Fit SH"
    bl_options = {"REGISTER", "UNDO"}
    GROUP = "fit"

    @classmethod
    def poll(cls, context):
        return context.mode == "OBJECT" and any(o.type == "MESH" for o in context.selected_objects)

    def execute(self, context):
        props = settings.resolve(self, context)
        depsgraph = context.evaluated_depsgraph_get()
        done, failed, missing = 0, [], None
        lanczos = props.lanczos_l0 if props.use_lanczos else None
        if lanczos is not None and lanczos > props.lmax:
            self.report({"ERROR"}, "Lanczos l0 = {} is above lmax = {}".format(lanczos, props.lmax))
            return {"CANCELLED"}
        unit = units.record(context.scene)
        objs = _selected_meshes(context)
        with Progress(context, "Fit SH", len(objs)) as progress:
            for k, obj in enumerate(objs):
                progress.update(k)
                try:
                    pos, tri = meshdata.object_arrays(obj, depsgraph)
                    # Exact measures of the mesh as it is (all bodies), always stored.
                    measures = _native.mesh_measures(pos, tri)
                    obj[PREFIX + "input_volume"] = float(measures["volume"])
                    obj[PREFIX + "input_area"] = float(measures["area"])
                    obj[PREFIX + "metres_per_unit"] = unit["metres_per_unit"]
                    obj[PREFIX + "length_unit"] = unit["length_unit"]
                    try:
                        fit = _native.fit_mesh(pos, tri, props.lmax, lanczos, props.use_outer_shell,
                                               DESCRIBE[props.describe_repr], props.describe_oversampling)
                    except _native.MissingFunction as e:
                        missing = str(e)
                        done += 1
                        continue
                    _clear_descriptors(obj)
                    _store_fit(obj, fit, props.lmax, lanczos)
                    if props.make_reconstruction:
                        rpos, rtri = _native.reconstruct(fit.coeffs, props.reconstruction_resolution)
                        mesh = meshdata.new_mesh(obj.name + " SH", rpos, rtri)
                        rec = bpy.data.objects.new(obj.name + " SH", mesh)
                        m = frame_matrix(fit.rotation, fit.centroid)
                        m[0, 3] += 1.2 * max(obj.dimensions)  # beside the original, along +x
                        rec.matrix_world = [list(r) for r in m]
                        rec[PREFIX + "source"] = obj.name
                        for coll in obj.users_collection:
                            coll.objects.link(rec)
                    done += 1
                except (_native.ShgrainError, ValueError) as e:
                    failed.append("{}: {}".format(obj.name, e))
        for msg in failed:
            self.report({"ERROR"}, msg)
        if done == 0:
            return {"CANCELLED"}
        if missing:
            self.report({"WARNING"}, "stored mesh measures only: " + missing)
        else:
            self.report({"INFO"}, "fitted {} grain(s), lmax {}".format(done, props.lmax))
        return {"FINISHED"}


def save_model(model, out, scene, source):
    """Write ``model`` to ``out`` (atomically) with the scene's unit record as its first member
    (:func:`units.stamp_model_json`); ``source`` says what the coefficients' units are."""
    os.makedirs(os.path.dirname(out), exist_ok=True)
    tmp = out + ".shgrain-tmp"
    model.save(tmp)
    try:
        with open(tmp, encoding="utf-8") as f:
            text = f.read()
        rec = units.record(scene)
        rec["coefficients"] = source
        with open(tmp, "w", encoding="utf-8") as f:
            f.write(units.stamp_model_json(text, rec))
        os.replace(tmp, out)
    finally:
        if os.path.exists(tmp):
            os.remove(tmp)


class MESH_OT_shgrain_fit_population(Operator):
    """Fit a population model to the selected fitted grains or to a coefficient file"""

    bl_idname = "mesh.shgrain_fit_population"
    bl_label = "Fit Population"
    bl_options = {"REGISTER"}
    GROUP = "population"

    @classmethod
    def poll(cls, context):
        return context.mode == "OBJECT"

    def execute(self, context):
        props = settings.resolve(self, context)
        try:
            out = output_path(props.model_output_path, "model")
            if props.population_source == "FILE":
                table = read_table(props.coefficients_path)
                source = "the coefficient file's units: {}".format(props.coefficients_path)
            else:
                rows, names = [], []
                for obj in _selected_meshes(context):
                    if PREFIX + "coeffs" not in obj:
                        raise ValueError("{} has no SH fit: run Fit SH first".format(obj.name))
                    rows.append(np.array(obj[PREFIX + "coeffs"], dtype=np.float64))
                    names.append(obj.name)
                if len({len(r) for r in rows}) > 1:
                    raise ValueError("the selected grains were fitted with different degrees")
                if len(rows) < 2:
                    raise ValueError("select at least two fitted grains")
                table = _native.CoeffTable.from_rows(names, np.stack(rows))
                source = "Blender units of this scene"
            with Progress(context, "Fit Population", 1) as progress:
                model = _native.Model.fit(
                    table, props.model_kind,
                    variance=props.model_variance if props.model_reduction == "VARIANCE" else None,
                    components=props.model_components if props.model_reduction == "COUNT" else None,
                    clusters=props.model_cluster_count if props.model_clusters == "N" else props.model_clusters,
                    size_joint=props.model_size == "joint", folds=props.model_folds, seed=props.model_seed)
                save_model(model, out, context.scene, source)
                progress.update(1)
        except (_native.ShgrainError, ValueError, OSError) as e:
            self.report({"ERROR"}, str(e))
            return {"CANCELLED"}
        self.report({"INFO"}, "model of {} grains ({} components) saved to {}".format(
            len(table), model.components, out))
        return {"FINISHED"}


def read_table(path):
    """The coefficient table (CSV + sidecar, or ``.anm``) at the user's ``path``, read by the
    library; a missing file is a ``ValueError`` naming it."""
    return _native.CoeffTable.read(input_path(path, "coefficient"))


def _ensure_collection(context, name):
    coll = bpy.data.collections.get(name)
    if coll is None:
        coll = bpy.data.collections.new(name)
        context.scene.collection.children.link(coll)
    return coll


def _draws(context, props, rng):
    """The prefix-stable stream of coefficient draws of the assembly (see
    :func:`assembly.valid_shapes`): ``draw(k)`` gives draws ``0..k``."""
    seed = props.assembly_seed
    if props.assembly_source == "MODEL":
        path = input_path(props.model_path, "model")
        model = _native.Model.load(path)
        # A model the add-on wrote records its length unit: its sizes are converted to this
        # scene's Blender units (coefficients scale with length). Other models are taken as
        # being in this scene's units.
        mpu = units.model_metres_per_unit(path)
        factor = mpu / units.metres_per_unit(context.scene) if mpu else 1.0
        # Grain i of `shgrain sample --seed S` depends only on (S, i): sampling more draws
        # keeps the first ones.
        return lambda k: model.sample(k, seed).values * factor
    table = read_table(props.assembly_table_path).values
    # Rows drawn without replacement while the table lasts, then with replacement.
    order = list(rng.permutation(len(table)))
    extra = np.random.default_rng([seed, 1])

    def draw(k):
        while len(order) < k:
            order.extend(extra.integers(0, len(table), k - len(order)))
        return table[np.asarray(order[:k], dtype=np.int64)]
    return draw


def generate_assembly(context, props):
    """Draw valid grains, size the box, place and build them; returns ``(objects, info)``.

    Raises ``ShgrainError`` / ``ValueError`` before any object is made; the caller reports.
    """
    n = props.grain_count
    linked = props.instancing == "LINKED"
    n_shapes = min(n, props.prototype_count) if linked else n
    rng = np.random.default_rng(props.assembly_seed)
    draw = _draws(context, props, rng)
    with Progress(context, "Reconstruct grains", n_shapes) as progress:
        shapes, skipped, reasons = assembly.valid_shapes(draw, n_shapes, props.grain_resolution)
        progress.update(n_shapes)
    coeffs = [c for c, _, _ in shapes]
    shapes = [(p, t) for _, p, t in shapes]
    which = np.arange(n) % n_shapes if linked else np.arange(n)
    radii = np.array([np.sqrt((p * p).sum(axis=1).max()) for p, _ in shapes])[which]
    box, raised = assembly.fit_box(props.box_size, radii, props.box_fit)
    try:
        matrices = assembly.placement_matrices(rng, radii, box)
    except placement.PlacementError:
        if props.box_fit != "GROW" or raised:
            raise
        # The user's box was too full for random sequential addition: raise it and place again.
        box, raised = assembly.fit_box(props.box_size, radii, props.box_fit, force_grow=True)
        matrices = assembly.placement_matrices(rng, radii, box)
    # The library checks the placed grains for overlap (independently of the ball criterion).
    placed = [(shapes[k][0] @ matrices[i, :3, :3].T + matrices[i, :3, 3], shapes[k][1]) for i, k in enumerate(which)]
    count, first = _native.count_overlaps(placed)
    if count:
        raise ValueError("the library found {} overlapping pair(s) after placement, first {}".format(count, first))
    coll = _ensure_collection(context, props.collection_name)
    with Progress(context, "Build objects", n) as progress:
        meshes = [meshdata.new_mesh("shgrain grain {}".format(k), p, t) for k, (p, t) in enumerate(shapes)]
        objects = []
        for i in range(n):
            k = int(which[i])
            obj = bpy.data.objects.new("grain {:05d}".format(i), meshes[k])
            obj[PREFIX + "coeffs"] = [float(v) for v in coeffs[k]]
            obj[PREFIX + "bounding_radius"] = float(radii[i])
            coll.objects.link(obj)
            objects.append(obj)
            if i % 64 == 0:
                progress.update(i)
        meshdata.set_world_matrices(objects, matrices)
    coll[PREFIX + "box"] = [float(v) for v in box]
    coll[PREFIX + "seed"] = int(props.assembly_seed)
    coll[PREFIX + "invalid_draws"] = int(skipped)
    coll[PREFIX + "metres_per_unit"] = units.metres_per_unit(context.scene)
    return objects, {"box": box, "raised": raised, "skipped": skipped, "reasons": reasons}


def settle(context, objects, box, frames, margin_fraction=0.02, keep_rigid_body=False):
    """Settle ``objects`` (:func:`assembly.settle`) and check them (:func:`assembly.check`)."""
    used = assembly.settle(context, objects, box, frames, margin_fraction, keep_rigid_body)
    result = assembly.check(context, objects, box)
    result.update(used)
    return result


class MESH_OT_shgrain_generate_assembly(Operator):
    """Generate virtual grains from a model and place them without overlap in a box"""

    bl_idname = "mesh.shgrain_generate_assembly"
    bl_label = "Generate Assembly"
    bl_options = {"REGISTER", "UNDO", "PRESET"}
    GROUP = "assembly"

    @classmethod
    def poll(cls, context):
        return context.mode == "OBJECT"

    def execute(self, context):
        props = settings.resolve(self, context)
        try:
            objects, info = generate_assembly(context, props)
        except (_native.ShgrainError, ValueError, OSError) as e:
            self.report({"ERROR"}, str(e))
            return {"CANCELLED"}
        box = info["box"]
        coll = bpy.data.collections[props.collection_name]
        if info["raised"]:
            self.report({"WARNING"}, "box raised from {:.4g} to {:.4g} so that the grains fit".format(
                props.box_size[2], box[2]))
        if info["skipped"]:
            self.report({"WARNING"}, "{} invalid draw(s) skipped and replaced by the next draws (e.g. {})".format(
                info["skipped"], info["reasons"][0]))
        msg = "placed {} grains in {} (box {:.4g} × {:.4g} × {:.4g})".format(
            len(objects), props.collection_name, box[0], box[1], box[2])
        if props.settle:
            try:
                r = settle(context, objects, tuple(box), props.settle_frames, props.settle_margin,
                           props.keep_rigid_body)
            except (_native.ShgrainError, ValueError, RuntimeError) as e:
                self.report({"ERROR"}, "settling failed: {}".format(e))
                return {"CANCELLED"}
            for k in ("overlaps", "lowest", "tolerance", "outside", "margin", "substeps"):
                coll[PREFIX + "settle_" + k] = r[k]
            summary = "{} overlapping pair(s) (library), lowest vertex {:.3g} (tolerance −{:.3g}), {} outside".format(
                r["overlaps"], r["lowest"], r["tolerance"], r["outside"])
            if not assembly.check_passes(r):
                self.report({"WARNING"}, "settled, but the check fails: {}{}".format(
                    summary, "; first pair {} / {}".format(*r["first_pair"]) if r["first_pair"] else ""))
                return {"FINISHED"}
            msg = "settled {} grains: {}".format(len(objects), summary)
        self.report({"INFO"}, msg)
        return {"FINISHED"}


def _rigid(m, name):
    """Rotation and translation of a world matrix that must be a rigid motion (the clump of a
    grain's mesh is placed as it is: a scaled object would need its own clump)."""
    r = m[:3, :3]
    if not np.allclose(r.T @ r, np.eye(3), atol=1e-6) or np.linalg.det(r) <= 0:
        raise ValueError("{} is scaled or mirrored: apply its scale (Ctrl A) before the export".format(name))
    return r, m[:3, 3]


def export_dem(context, props):
    """Clump each distinct grain mesh of the assembly collection, place the templates where the
    grains are and write the DEM input (and the clump files under ``clumps/``), in metres:
    every length is Blender units × the scene's unit scale. Returns ``(output folder, number
    of grains, number of templates, files written)``."""
    coll = bpy.data.collections.get(props.collection_name)
    if coll is None:
        raise ValueError("no collection named {!r}".format(props.collection_name))
    grains = sorted((o for o in coll.objects if o.type == "MESH" and PREFIX + "coeffs" in o), key=lambda o: o.name)
    if not grains:
        raise ValueError("collection {!r} holds no shgrain grains".format(coll.name))
    if PREFIX + "box" not in coll:
        raise ValueError("collection {!r} has no assembly box: generate it with Generate Assembly".format(coll.name))
    s = units.metres_per_unit(context.scene)
    box = [s * float(v) for v in coll[PREFIX + "box"]]
    out = output_path(props.dem_output_dir, "DEM files")
    depsgraph = context.evaluated_depsgraph_get()
    index, clumps, poses, names, templates = {}, [], [], [], []
    positions, rotations = np.empty((len(grains), 3)), np.empty((len(grains), 3, 3))
    with Progress(context, "Export for DEM", len(grains)) as progress:
        for i, obj in enumerate(grains):
            key = obj.data.name  # linked duplicates share one mesh: one template
            if key not in index:
                index[key] = len(clumps)
                pos, tri = meshdata.object_arrays(obj, depsgraph, world=False)
                clump = _native.Clump.of_mesh(pos * s if s != 1.0 else pos, tri, props.dem_spheres, props.dem_voxels)
                clumps.append(clump)
                poses.append(clump.template_pose())
                names.append("grain_{:04d}".format(len(names)))
                progress.update(i)
            k = index[key]
            r, t = _rigid(np.array(obj.matrix_world, dtype=np.float64), obj.name)
            centroid, body = poses[k]
            templates.append(k)
            positions[i] = r @ centroid + s * t
            rotations[i] = r @ body.T
    os.makedirs(os.path.join(out, "clumps"), exist_ok=True)
    for clump, name in zip(clumps, names):
        clump.write(os.path.join(out, "clumps", name + ".txt"))
    files = _native.export_dem(out, props.dem_format, clumps, names, templates, positions,
                               placement.quaternions(rotations), box, props.dem_density, props.dem_steps,
                               int(coll.get(PREFIX + "seed", 0)))
    units.write_folder_record(out, units.record(context.scene),
                              "every file in this folder: lengths in metres = Blender units × metres_per_unit")
    return out, len(grains), len(clumps), files


class MESH_OT_shgrain_export_dem(Operator):
    """Export the grains of the assembly collection as sphere clumps for a DEM code"""

    bl_idname = "mesh.shgrain_export_dem"
    bl_label = "Export for DEM"
    bl_options = {"REGISTER"}
    GROUP = "export"

    @classmethod
    def poll(cls, context):
        return context.mode == "OBJECT"

    def execute(self, context):
        props = settings.resolve(self, context)
        try:
            out, n, k, files = export_dem(context, props)
        except (_native.ShgrainError, ValueError, OSError) as e:
            self.report({"ERROR"}, str(e))
            return {"CANCELLED"}
        self.report({"INFO"}, "{} grains of {} clump templates: {} {} file(s) in {} (metres)".format(
            n, k, files, props.dem_format, out))
        return {"FINISHED"}


#: The operators by settings group (:mod:`.settings`).
OPERATORS = {cls.GROUP: cls for cls in (MESH_OT_shgrain_fit, MESH_OT_shgrain_fit_population,
                                       MESH_OT_shgrain_generate_assembly, MESH_OT_shgrain_export_dem)}
