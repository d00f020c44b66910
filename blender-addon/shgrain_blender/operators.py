# SPDX-License-Identifier: MIT OR Apache-2.0
"""Operators (``MESH_OT_shgrain_*``) and the scene settings they read.

Every operator catches library errors and reports them with ``self.report({'ERROR'}, ...)``:
nothing a user does here may raise out of ``execute`` or crash Blender. All numerical work is
done by libshgrain through :mod:`._native`; this module only moves data in and out of Blender.
"""

import os

import bpy
import numpy as np
from bpy.props import (
    BoolProperty,
    EnumProperty,
    FloatVectorProperty,
    IntProperty,
    FloatProperty,
    StringProperty,
)
from bpy.types import Operator, PropertyGroup

from . import _native, meshdata, placement

#: Custom-property prefix of everything the add-on stores on objects.
PREFIX = "shgrain_"


def _addon_dir():
    return os.path.dirname(os.path.abspath(__file__))


def output_path(path, what):
    """The absolute form of a user-chosen output ``path``; refuses empty paths and paths inside
    the add-on's own folder (which an update or uninstall would delete)."""
    if not path:
        raise ValueError("choose a file for the {}".format(what))
    p = os.path.realpath(bpy.path.abspath(path))
    here = os.path.realpath(_addon_dir())
    if p == here or p.startswith(here + os.sep):
        raise ValueError("the {} may not be written inside the add-on folder ({})".format(what, here))
    return p


class ShgrainSceneProperties(PropertyGroup):
    # Fit SH
    lmax: IntProperty(name="Degree", description="Maximum SH degree lmax", default=20, min=1, max=80)
    use_lanczos: BoolProperty(
        name="Lanczos", description="Apply the Lanczos sigma filter to the coefficients", default=False)
    use_outer_shell: BoolProperty(
        name="Outer shell", description="Fit the grain's outer closed shell, setting aside other bodies "
        "(cavities, fragments) as `shgrain fit` does", default=True)
    lanczos_l0: IntProperty(
        name="From degree", description="Degree l0 the Lanczos filter starts from (at most lmax)",
        default=10, min=0, max=80)
    make_reconstruction: BoolProperty(
        name="Reconstruction", description="Add the SH surface as a new object beside each grain",
        default=False)
    reconstruction_resolution: IntProperty(
        name="Resolution", description="Geodesic sphere resolution n (20·n² triangles)",
        default=16, min=1, max=200)
    describe_repr: EnumProperty(
        name="Descriptors",
        items=(("BOTH", "Both", "Descriptors of the mesh and of the SH form (`shgrain describe --repr both`)"),
               ("MESH", "Mesh", "Descriptors of the fitted mesh (`--repr mesh`)"),
               ("SH", "SH", "Descriptors of the SH form (`--repr sh`)"),
               ("NONE", "None", "Coefficients and frame only")),
        default="BOTH")
    describe_oversampling: FloatProperty(
        name="Oversampling", description="Grid oversampling of the SH area and curvature integrals "
        "(`shgrain describe --oversampling`)", default=3.0, min=1.0, max=16.0)
    # Fit population
    population_source: EnumProperty(
        name="Source",
        items=(("SELECTED", "Selected grains", "Coefficients of the selected fitted grains"),
               ("FILE", "File", "A coefficient table (.csv with its .json sidecar) or an .anm file")),
        default="SELECTED")
    coefficients_path: StringProperty(name="Coefficients", subtype="FILE_PATH")
    model_kind: EnumProperty(
        name="Model",
        items=(("gaussian", "Gaussian", "Independent normal principal components"),
               ("nataf", "Nataf", "Marginals transformed to normal, then PCA"),
               ("kde", "KDE", "Gaussian-kernel density estimate on the components"),
               ("mkde", "Manifold KDE", "Per-point covariance from nearest neighbours")),
        default="kde")
    model_reduction: EnumProperty(
        name="Components",
        items=(("VARIANCE", "Variance", "Keep the fewest components reaching a variance fraction (--variance)"),
               ("COUNT", "Count", "Keep a fixed number of components (--components)")),
        default="VARIANCE")
    model_variance: FloatProperty(
        name="Variance", description="Fraction of the variance kept by the PCA", default=0.99,
        min=0.01, max=1.0)
    model_components: IntProperty(name="Count", description="Principal components kept", default=3, min=1)
    model_clusters: EnumProperty(
        name="Clusters",
        items=(("auto", "Auto", "Number of clusters chosen by the silhouette"),
               ("none", "None", "One population"),
               ("N", "Fixed", "A fixed number of clusters")),
        default="none")
    model_cluster_count: IntProperty(name="Count", default=2, min=1, max=32)
    model_size: EnumProperty(
        name="Size",
        items=(("independent", "Independent", "Size independent of shape"),
               ("joint", "Joint", "Size modelled jointly with shape")),
        default="independent")
    model_folds: IntProperty(name="Folds", description="Folds of the cross-validation (KDE, M-KDE)",
                             default=4, min=2)
    model_seed: IntProperty(name="Seed", default=0, min=0)
    model_output_path: StringProperty(name="Save model", subtype="FILE_PATH", default="//grains-model.json")
    # Generate assembly
    assembly_source: EnumProperty(
        name="Grains from",
        items=(("MODEL", "Model", "Sample virtual grains from a population model file"),
               ("TABLE", "Coefficient table", "Draw grains from a coefficient table (e.g. the virtual.csv "
                "of `shgrain sample`)")),
        default="MODEL")
    assembly_table_path: StringProperty(name="Table", subtype="FILE_PATH")
    model_path: StringProperty(name="Model", subtype="FILE_PATH", default="//grains-model.json")
    grain_count: IntProperty(name="Grains", default=200, min=1, max=100000)
    assembly_seed: IntProperty(name="Seed", default=0, min=0)
    box_size: FloatVectorProperty(name="Box", size=3, default=(1.0, 1.0, 1.0), min=0.0, subtype="XYZ")
    grain_resolution: IntProperty(
        name="Mesh resolution", description="Geodesic sphere resolution n of each grain (20·n² triangles)",
        default=6, min=1, max=64)
    instancing: EnumProperty(
        name="Objects",
        items=(("SEPARATE", "Separate meshes", "Every grain has its own shape"),
               ("LINKED", "Linked duplicates", "Grains share the meshes of a few sampled prototypes")),
        default="SEPARATE")
    prototype_count: IntProperty(name="Prototypes", default=20, min=1)
    collection_name: StringProperty(name="Collection", default="shgrain assembly")
    settle: BoolProperty(name="Settle", description="Let the grains fall with rigid-body physics",
                         default=False)
    settle_frames: IntProperty(name="Frames", default=120, min=1, max=10000)
    # Export for DEM
    dem_format: EnumProperty(
        name="Format",
        items=(("liggghts", "LIGGGHTS", "in.liggghts + templates/ (inserts the grains itself)"),
               ("yade", "YADE", "yade_run.py with the assembly's positions and orientations"),
               ("lammps", "LAMMPS", "in.lammps + templates/*.mol (inserts the grains itself)"),
               ("pfc", "PFC", "pfc_run.p3dat with the assembly's positions and orientations"),
               ("mercurydpm", "MercuryDPM", "templates/*.clump + mercury_assembly.txt")),
        default="yade")
    dem_spheres: IntProperty(name="Spheres", description="Spheres per clump", default=20, min=1)
    dem_voxels: IntProperty(name="Voxels", description="Voxels along a grain's longest side", default=48,
                            min=8, max=1024)
    dem_density: FloatProperty(name="Density", description="Grain density (kg/m³)", default=2650.0, min=1e-6)
    dem_steps: IntProperty(name="Steps", description="Time steps of the DEM run", default=20000, min=1)
    dem_output_dir: StringProperty(name="Output folder", subtype="DIR_PATH", default="//dem")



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
        for col in _native.DESCRIPTOR_COLUMNS:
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

    @classmethod
    def poll(cls, context):
        return context.mode == "OBJECT" and any(o.type == "MESH" for o in context.selected_objects)

    def execute(self, context):
        props = context.scene.shgrain
        depsgraph = context.evaluated_depsgraph_get()
        done, failed, missing = 0, [], None
        for obj in _selected_meshes(context):
            try:
                pos, tri = meshdata.object_arrays(obj, depsgraph)
                # Exact measures of the mesh as it is (all bodies), always stored.
                measures = _native.mesh_measures(pos, tri)
                obj[PREFIX + "input_volume"] = float(measures["volume"])
                obj[PREFIX + "input_area"] = float(measures["area"])
                try:
                    fit = _native.fit_mesh(pos, tri, props.lmax, props.lanczos_l0 if props.use_lanczos else None,
                                           props.use_outer_shell, DESCRIBE[props.describe_repr],
                                           props.describe_oversampling)
                except _native.MissingFunction as e:
                    missing = str(e)
                    done += 1
                    continue
                _clear_descriptors(obj)
                _store_fit(obj, fit, props.lmax, props.lanczos_l0 if props.use_lanczos else None)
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


class MESH_OT_shgrain_fit_population(Operator):
    """Fit a population model to the selected fitted grains or to a coefficient file"""

    bl_idname = "mesh.shgrain_fit_population"
    bl_label = "Fit Population"

    def execute(self, context):
        props = context.scene.shgrain
        try:
            out = output_path(props.model_output_path, "model")
            if props.population_source == "FILE":
                table = read_table(props.coefficients_path)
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
            model = _native.Model.fit(
                table, props.model_kind,
                variance=props.model_variance if props.model_reduction == "VARIANCE" else None,
                components=props.model_components if props.model_reduction == "COUNT" else None,
                clusters=props.model_cluster_count if props.model_clusters == "N" else props.model_clusters,
                size_joint=props.model_size == "joint", folds=props.model_folds, seed=props.model_seed)
            os.makedirs(os.path.dirname(out), exist_ok=True)
            model.save(out)
        except (_native.ShgrainError, ValueError, OSError) as e:
            self.report({"ERROR"}, str(e))
            return {"CANCELLED"}
        self.report({"INFO"}, "model of {} grains ({} components) saved to {}".format(
            len(table), model.components, out))
        return {"FINISHED"}
def read_table(path):
    """The coefficient table (CSV + sidecar, or ``.anm``) at the user's ``path``, read by the
    library; a missing file is a ``ValueError`` naming it."""
    p = bpy.path.abspath(path)
    if not p or not os.path.isfile(p):
        raise ValueError("coefficient file {!r} does not exist".format(path))
    return _native.CoeffTable.read(p)


def _ensure_collection(context, name):
    coll = bpy.data.collections.get(name)
    if coll is None:
        coll = bpy.data.collections.new(name)
        context.scene.collection.children.link(coll)
    return coll


def generate_assembly(context, props):
    """Sample, orient, place and build the grains; returns the new objects.

    Raises ``ShgrainError`` / ``ValueError``; the caller reports.
    """
    n = props.grain_count
    linked = props.instancing == "LINKED"
    n_shapes = min(n, props.prototype_count) if linked else n
    rng = np.random.default_rng(props.assembly_seed)
    if props.assembly_source == "MODEL":
        path = bpy.path.abspath(props.model_path)
        if not os.path.isfile(path):
            raise ValueError("model file {!r} does not exist".format(props.model_path))
        # Sizes and shapes from the model: `shgrain sample -n N --seed S`'s grains.
        coeffs = _native.Model.load(path).sample(n_shapes, props.assembly_seed).values
    else:
        table = read_table(props.assembly_table_path).values
        # Rows drawn without replacement while the table lasts, then with replacement.
        pick = rng.permutation(len(table))[:n_shapes] if n_shapes <= len(table) else \
            rng.integers(0, len(table), n_shapes)
        coeffs = table[pick]
    shapes = [_native.reconstruct(c, props.grain_resolution) for c in coeffs]
    which = np.arange(n) % n_shapes if linked else np.arange(n)
    rot = placement.random_rotations(rng, n)
    radii = np.array([np.sqrt((p * p).sum(axis=1).max()) for p, _ in shapes])[which]
    centres = placement.place_spheres(rng, radii, np.array(props.box_size))
    matrices = np.zeros((n, 4, 4))
    matrices[:, :3, :3] = rot
    matrices[:, :3, 3] = centres
    matrices[:, 3, 3] = 1.0
    # The library checks the placed grains for overlap (independently of the ball criterion).
    placed = [(shapes[k][0] @ rot[i].T + centres[i], shapes[k][1]) for i, k in enumerate(which)]
    count, first = _native.count_overlaps(placed)
    if count:
        raise ValueError("the library found {} overlapping pair(s) after placement, first {}".format(
            count, first))
    coll = _ensure_collection(context, props.collection_name)
    meshes = [meshdata.new_mesh("shgrain grain {}".format(k), p, t) for k, (p, t) in enumerate(shapes)]
    objects = []
    for i in range(n):
        k = int(which[i])
        obj = bpy.data.objects.new("grain {:05d}".format(i), meshes[k])
        obj[PREFIX + "coeffs"] = [float(v) for v in coeffs[k]]
        obj[PREFIX + "bounding_radius"] = float(radii[i])
        coll.objects.link(obj)
        objects.append(obj)
    meshdata.set_world_matrices(objects, matrices)
    coll[PREFIX + "box"] = list(props.box_size)
    coll[PREFIX + "seed"] = int(props.assembly_seed)
    return objects


def settle(context, objects, box, frames):
    """Drop ``objects`` under gravity in an open box with Blender's rigid-body world, then keep
    their final transforms (the simulation is baked away)."""
    scene = context.scene
    if scene.rigidbody_world is None:
        bpy.ops.rigidbody.world_add()
    world = scene.rigidbody_world
    world.point_cache.frame_start = scene.frame_start
    world.point_cache.frame_end = scene.frame_start + frames
    # Enough substeps and thick walls that falling grains do not tunnel through them.
    world.substeps_per_frame = max(world.substeps_per_frame, 20)
    world.solver_iterations = max(world.solver_iterations, 20)
    walls = []
    bx, by, bz = box
    t = 0.25 * max(box)
    specs = [((bx / 2, by / 2, -t / 2), (bx + 2 * t, by + 2 * t, t))]
    for cx, sx in ((-t / 2, t), (bx + t / 2, t)):
        specs.append(((cx, by / 2, bz / 2), (sx, by + 2 * t, bz)))
    for cy, sy in ((-t / 2, t), (by + t / 2, t)):
        specs.append(((bx / 2, cy, bz / 2), (bx, sy, bz)))
    for k, (c, s) in enumerate(specs):
        mesh = bpy.data.meshes.new("shgrain wall {}".format(k))
        # Centred on the object's origin: the BOX collision shape is the bounding box about it.
        v = np.array([[x, y, z] for x in (-.5, .5) for y in (-.5, .5) for z in (-.5, .5)]) * s
        f = [(0, 1, 3, 2), (4, 6, 7, 5), (0, 4, 5, 1), (2, 3, 7, 6), (0, 2, 6, 4), (1, 5, 7, 3)]
        mesh.from_pydata(v.tolist(), [], f)
        wall = bpy.data.objects.new("shgrain wall {}".format(k), mesh)
        wall.location = c
        scene.collection.objects.link(wall)
        walls.append(wall)
    for obj in walls + list(objects):
        world.collection = world.collection or bpy.data.collections.new("RigidBodyWorld")
        world.collection.objects.link(obj)
    for obj in walls:
        obj.rigid_body.type = "PASSIVE"
        obj.rigid_body.collision_shape = "BOX"
    for obj in objects:
        obj.rigid_body.collision_shape = "CONVEX_HULL"
        obj.rigid_body.friction = 0.6
    for f in range(scene.frame_start, scene.frame_start + frames + 1):
        scene.frame_set(f)
    final = [o.matrix_world.copy() for o in objects]
    for obj in walls + list(objects):
        world.collection.objects.unlink(obj)
    for obj, m in zip(objects, final):
        obj.matrix_world = m
    for wall in walls:
        bpy.data.objects.remove(wall)
    scene.frame_set(scene.frame_start)


class MESH_OT_shgrain_generate_assembly(Operator):
    """Generate virtual grains from a model and place them without overlap in a box"""

    bl_idname = "mesh.shgrain_generate_assembly"
    bl_label = "Generate Assembly"
    bl_options = {"REGISTER", "UNDO"}

    def execute(self, context):
        props = context.scene.shgrain
        try:
            objects = generate_assembly(context, props)
            if props.settle:
                settle(context, objects, tuple(props.box_size), props.settle_frames)
        except (_native.ShgrainError, ValueError, OSError) as e:
            self.report({"ERROR"}, str(e))
            return {"CANCELLED"}
        self.report({"INFO"}, "placed {} grains in {}".format(len(objects), props.collection_name))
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
    grains are and write the DEM input (and the clump files under ``clumps/``); returns
    ``(output folder, number of grains, number of templates, files written)``."""
    coll = bpy.data.collections.get(props.collection_name)
    if coll is None:
        raise ValueError("no collection named {!r}".format(props.collection_name))
    grains = sorted((o for o in coll.objects if o.type == "MESH" and PREFIX + "coeffs" in o), key=lambda o: o.name)
    if not grains:
        raise ValueError("collection {!r} holds no shgrain grains".format(coll.name))
    if PREFIX + "box" not in coll:
        raise ValueError("collection {!r} has no assembly box: generate it with Generate Assembly".format(coll.name))
    box = [float(v) for v in coll[PREFIX + "box"]]
    out = output_path(props.dem_output_dir, "DEM files")
    depsgraph = context.evaluated_depsgraph_get()
    index, clumps, poses, names, templates = {}, [], [], [], []
    positions, rotations = np.empty((len(grains), 3)), np.empty((len(grains), 3, 3))
    for i, obj in enumerate(grains):
        key = obj.data.name  # linked duplicates share one mesh: one template
        if key not in index:
            index[key] = len(clumps)
            pos, tri = meshdata.object_arrays(obj, depsgraph, world=False)
            clump = _native.Clump.of_mesh(pos, tri, props.dem_spheres, props.dem_voxels)
            clumps.append(clump)
            poses.append(clump.template_pose())
            names.append("grain_{:04d}".format(len(names)))
        k = index[key]
        r, t = _rigid(np.array(obj.matrix_world, dtype=np.float64), obj.name)
        centroid, body = poses[k]
        templates.append(k)
        positions[i] = r @ centroid + t
        rotations[i] = r @ body.T
    os.makedirs(os.path.join(out, "clumps"), exist_ok=True)
    for clump, name in zip(clumps, names):
        clump.write(os.path.join(out, "clumps", name + ".txt"))
    files = _native.export_dem(out, props.dem_format, clumps, names, templates, positions,
                               placement.quaternions(rotations), box, props.dem_density, props.dem_steps,
                               int(coll.get(PREFIX + "seed", 0)))
    return out, len(grains), len(clumps), files


class MESH_OT_shgrain_export_dem(Operator):
    """Export the grains of the assembly collection as sphere clumps for a DEM code"""

    bl_idname = "mesh.shgrain_export_dem"
    bl_label = "Export for DEM"

    def execute(self, context):
        props = context.scene.shgrain
        try:
            out, n, k, files = export_dem(context, props)
        except (_native.ShgrainError, ValueError, OSError) as e:
            self.report({"ERROR"}, str(e))
            return {"CANCELLED"}
        self.report({"INFO"}, "{} grains of {} clump templates: {} {} file(s) in {}".format(
            n, k, files, props.dem_format, out))
        return {"FINISHED"}
