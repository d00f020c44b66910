# SPDX-License-Identifier: MIT OR Apache-2.0
"""The settings of the four operators, declared once.

Each operator carries its own group of properties (so the redo panel shows them and Python
calls set them: ``bpy.ops.mesh.shgrain_fit(lmax=12)``); the scene holds the same settings
(``Scene.shgrain``) for the sidebar panels. An operator property that the caller did not set
takes the scene's value (:func:`resolve`), and is then set on the operator, so the redo panel
shows the values that were used. The properties are built at register time because the range
of ``lmax``, the defaults of ``lmax`` and of the descriptor oversampling and the list of DEM
formats come from the loaded library (``shg_fit_lmax_max``, ``shg_fit_lmax_default``,
``shg_describe_oversampling_default``, ``shg_dem_format_name``): the add-on keeps no copy.

Lengths are in Blender units; ``units.record`` says what one is.
"""

import bpy
from . import _native
from bpy.props import BoolProperty, EnumProperty, FloatProperty, FloatVectorProperty, IntProperty, StringProperty
from bpy.types import PropertyGroup

# Operator properties are not remembered between calls (SKIP_SAVE): a property that is not
# passed falls back to the scene's setting, never to the last call's.
_OP = {"SKIP_SAVE"}
#: Path properties accept `//` (beside the .blend); Blender 5.0 wants that declared.
_REL = {"PATH_SUPPORTS_BLEND_RELATIVE"} if bpy.app.version >= (5, 0, 0) else set()


def fit(lmax_max, options=frozenset()):
    """Fit SH; ``lmax_max`` is the library's highest degree."""
    o = set(options)
    return {
        "lmax": IntProperty(name="Degree", description="Maximum SH degree lmax (the library accepts 0 to {})".format(
            lmax_max), default=_native.fit_lmax_default(), min=1, max=lmax_max, options=o),
        "use_lanczos": BoolProperty(
            name="Lanczos", description="Apply the Lanczos sigma filter to the coefficients", default=False, options=o),
        "use_outer_shell": BoolProperty(
            name="Outer shell", description="Fit the grain's outer closed shell, setting aside other bodies "
            "(cavities, fragments) as `shgrain fit` does", default=True, options=o),
        "lanczos_l0": IntProperty(
            name="From degree", description="Degree l0 the Lanczos filter starts from (at most lmax)",
            default=10, min=0, max=lmax_max, options=o),
        "make_reconstruction": BoolProperty(
            name="Reconstruction", description="Add the SH surface as a new object beside each grain",
            default=False, options=o),
        "reconstruction_resolution": IntProperty(
            name="Resolution", description="Geodesic sphere resolution n (20·n² triangles)",
            default=16, min=1, max=200, options=o),
        "describe_repr": EnumProperty(
            name="Descriptors",
            items=(("BOTH", "Both", "Descriptors of the mesh and of the SH form (`shgrain describe --repr both`)"),
                   ("MESH", "Mesh", "Descriptors of the fitted mesh (`--repr mesh`)"),
                   ("SH", "SH", "Descriptors of the SH form (`--repr sh`)"),
                   ("NONE", "None", "Coefficients and frame only")),
            default="BOTH", options=o),
        "describe_oversampling": FloatProperty(
            name="Oversampling", description="Grid oversampling of the SH area and curvature integrals "
            "(`shgrain describe --oversampling`)", default=_native.describe_oversampling_default(), min=1.0, max=16.0,
            options=o),
    }


def population(options=frozenset()):
    o = set(options)
    return {
        "population_source": EnumProperty(
            name="Source",
            items=(("SELECTED", "Selected grains", "Coefficients of the selected fitted grains"),
                   ("FILE", "File", "A coefficient table (.csv with its .json sidecar) or an .anm file")),
            default="SELECTED", options=o),
        "coefficients_path": StringProperty(name="Coefficients", subtype="FILE_PATH", options=o | _REL),
        "model_kind": EnumProperty(
            name="Model",
            items=(("gaussian", "Gaussian", "Independent normal principal components"),
                   ("nataf", "Nataf", "Marginals transformed to normal, then PCA"),
                   ("kde", "KDE", "Gaussian-kernel density estimate on the components"),
                   ("mkde", "Manifold KDE", "Per-point covariance from nearest neighbours")),
            default="kde", options=o),
        "model_reduction": EnumProperty(
            name="Components",
            items=(("VARIANCE", "Variance", "Keep the fewest components reaching a variance fraction (--variance)"),
                   ("COUNT", "Count", "Keep a fixed number of components (--components)")),
            default="VARIANCE", options=o),
        "model_variance": FloatProperty(
            name="Variance", description="Fraction of the variance kept by the PCA", default=0.99,
            min=0.01, max=1.0, options=o),
        "model_components": IntProperty(name="Count", description="Principal components kept", default=3, min=1,
                                        options=o),
        "model_clusters": EnumProperty(
            name="Clusters",
            items=(("auto", "Auto", "Number of clusters chosen by the silhouette"),
                   ("none", "None", "One population"),
                   ("N", "Fixed", "A fixed number of clusters")),
            default="none", options=o),
        "model_cluster_count": IntProperty(name="Count", default=2, min=1, max=32, options=o),
        "model_size": EnumProperty(
            name="Size",
            items=(("independent", "Independent", "Size independent of shape"),
                   ("joint", "Joint", "Size modelled jointly with shape")),
            default="independent", options=o),
        "model_folds": IntProperty(name="Folds", description="Folds of the cross-validation (KDE, M-KDE)",
                                   default=4, min=2, options=o),
        "model_seed": IntProperty(name="Seed", default=0, min=0, options=o),
        "model_output_path": StringProperty(
            name="Save model", description="Model file to write (`//` = beside the saved .blend)",
            subtype="FILE_PATH", default="//grains-model.json", options=o | _REL),
    }


def assembly(options=frozenset()):
    o = set(options)
    return {
        "assembly_source": EnumProperty(
            name="Grains from",
            items=(("MODEL", "Model", "Sample virtual grains from a population model file"),
                   ("TABLE", "Coefficient table", "Draw grains from a coefficient table (e.g. the virtual.csv "
                    "of `shgrain sample`)")),
            default="MODEL", options=o),
        "assembly_table_path": StringProperty(name="Table", subtype="FILE_PATH", options=o | _REL),
        "model_path": StringProperty(name="Model", description="Model file (`//` = beside the saved .blend)",
                                     subtype="FILE_PATH", default="//grains-model.json", options=o | _REL),
        "grain_count": IntProperty(name="Grains", default=200, min=1, max=100000, options=o),
        "assembly_seed": IntProperty(name="Seed", default=0, min=0, options=o),
        "box_size": FloatVectorProperty(name="Box", size=3, default=(1.0, 1.0, 1.0), min=0.0, subtype="XYZ",
                                        unit="LENGTH", options=o),
        "box_fit": EnumProperty(
            name="Box fit",
            items=(("GROW", "Raise to fit", "Raise the box's height (footprint kept) when the grains need more room"),
                   ("FIXED", "Fixed", "Keep the box; refuse before any work when the grains need more room")),
            default="GROW", options=o),
        "grain_resolution": IntProperty(
            name="Mesh resolution", description="Geodesic sphere resolution n of each grain (20·n² triangles)",
            default=6, min=1, max=64, options=o),
        "instancing": EnumProperty(
            name="Objects",
            items=(("SEPARATE", "Separate meshes", "Every grain has its own shape"),
                   ("LINKED", "Linked duplicates", "Grains share the meshes of a few sampled prototypes")),
            default="SEPARATE", options=o),
        "prototype_count": IntProperty(name="Prototypes", default=20, min=1, options=o),
        "collection_name": StringProperty(name="Collection", default="shgrain assembly", options=o),
        "settle": BoolProperty(name="Settle", description="Let the grains fall with rigid-body physics, then check "
                               "them for overlap and for the floor", default=False, options=o),
        "settle_frames": IntProperty(name="Frames", default=120, min=1, max=10000, options=o),
        "settle_margin": FloatProperty(
            name="Margin", description="Collision margin as a fraction of the mean bounding radius of the grains "
            "(outside the convex hulls: grains rest this far apart)", default=0.02, min=0.0, max=0.2, options=o),
        "keep_rigid_body": BoolProperty(
            name="Keep rigid bodies", description="Leave the grains in the rigid-body world after settling "
            "(default: plain meshes at their settled transforms)", default=False, options=o),
    }


#: How the panel labels the library's DEM formats (a format without a label here shows its name).
_DEM_LABELS = {
    "liggghts": ("LIGGGHTS", "in.liggghts + templates/ (inserts the grains itself)"),
    "yade": ("YADE", "yade_run.py with the assembly's positions and orientations"),
    "lammps": ("LAMMPS", "in.lammps + templates/*.mol (inserts the grains itself)"),
    "pfc": ("PFC", "pfc_run.p3dat with the assembly's positions and orientations"),
    "mercurydpm": ("MercuryDPM", "templates/*.clump + mercury_assembly.txt"),
}


def dem_format_items():
    """The Format menu: every DEM format of the loaded library (``shgrain export-dem --format``),
    in its code order."""
    return tuple((name,) + _DEM_LABELS.get(name, (name, "shgrain export-dem --format " + name))
                 for name in _native.dem_formats())


def export(options=frozenset()):
    o = set(options)
    return {
        "collection_name": StringProperty(name="Collection", default="shgrain assembly", options=o),
        "dem_format": EnumProperty(
            name="Format",
            items=dem_format_items(), default="yade", options=o),
        "dem_spheres": IntProperty(name="Spheres", description="Spheres per clump", default=20, min=1, options=o),
        "dem_voxels": IntProperty(name="Voxels", description="Voxels along a grain's longest side", default=48,
                                  min=8, max=1024, options=o),
        "dem_density": FloatProperty(name="Density", description="Grain density (kg/m³)", default=2650.0, min=1e-6,
                                     options=o),
        "dem_steps": IntProperty(name="Step cap", description="Most time steps of the DEM run (it stops once settled)", default=2000000, min=1,
                                 options=o),
        "dem_output_dir": StringProperty(
            name="Output folder", description="Folder of the DEM files (`//` = beside the saved .blend)",
            subtype="DIR_PATH", default="//dem", options=o | _REL),
    }


#: The property groups of the operators, by group name.
GROUPS = {
    "fit": lambda lmax_max, o: fit(lmax_max, o),
    "population": lambda lmax_max, o: population(o),
    "assembly": lambda lmax_max, o: assembly(o),
    "export": lambda lmax_max, o: export(o),
}


class ShgrainSceneProperties(PropertyGroup):
    """The panels' settings (every operator's properties); filled by :func:`install`."""


def install(operator_classes, lmax_max):
    """Put the property annotations on the scene group and on each operator class (a dict
    group name → class) before they are registered."""
    scene = {}
    for name, make in GROUPS.items():
        scene.update(make(lmax_max, ()))
        cls = operator_classes.get(name)
        if cls is not None:
            cls.__annotations__ = make(lmax_max, _OP)
            cls.SETTINGS = tuple(cls.__annotations__)
    ShgrainSceneProperties.__annotations__ = scene


def resolve(op, context):
    """Fill every property of operator ``op`` that the caller did not set from the scene's
    settings (``Scene.shgrain``) and return ``op``, whose properties are then the values used."""
    scene = context.scene.shgrain
    for name in op.SETTINGS:
        if not op.properties.is_property_set(name):
            value = getattr(scene, name)
            setattr(op, name, tuple(value) if name == "box_size" else value)
    return op
