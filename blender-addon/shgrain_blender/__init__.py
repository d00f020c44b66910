# SPDX-License-Identifier: MIT OR Apache-2.0
"""shgrain for Blender: spherical-harmonics models of soil and rock grains.

Shaped like Blender's bundled 3D-Print Toolbox: this file registers a ``classes`` tuple and the
scene settings; ``operators.py`` holds the ``MESH_OT_shgrain_*`` operators, ``ui.py`` the
sidebar panels, ``preferences.py`` the add-on preferences, and ``_native.py`` is the only
module that talks to ``libshgrain.so`` (through ctypes).

Two hosts are supported: Blender 3.4 as a legacy add-on (``bl_info`` below) and Blender 4.2+
(tested with the ``bpy`` 5.0.1 module) as an extension (``blender_manifest.toml``).
"""

bl_info = {
    "name": "shgrain",
    "author": "shgrain developers",
    "version": (0, 1, 0),
    "blender": (3, 4, 0),
    "location": "3D View > Sidebar > shgrain",
    "description": "Spherical-harmonics fits of grains, grain populations, virtual assemblies and DEM export",
    "category": "Mesh",
}

if "bpy" in locals():
    import importlib

    importlib.reload(_native)  # noqa: F821
    importlib.reload(units)  # noqa: F821
    importlib.reload(progress)  # noqa: F821
    importlib.reload(settings)  # noqa: F821
    importlib.reload(assembly)  # noqa: F821
    importlib.reload(meshdata)  # noqa: F821
    importlib.reload(placement)  # noqa: F821
    importlib.reload(operators)  # noqa: F821
    importlib.reload(ui)  # noqa: F821
    importlib.reload(preferences)  # noqa: F821
else:
    import bpy
    from bpy.props import PointerProperty

    from . import _native, assembly, meshdata, operators, placement, preferences, progress, settings, ui, units

classes = (
    preferences.ShgrainPreferences,
    settings.ShgrainSceneProperties,
    operators.MESH_OT_shgrain_fit,
    operators.MESH_OT_shgrain_fit_population,
    operators.MESH_OT_shgrain_generate_assembly,
    operators.MESH_OT_shgrain_export_dem,
    ui.VIEW3D_PT_shgrain_fit,
    ui.VIEW3D_PT_shgrain_population,
    ui.VIEW3D_PT_shgrain_assembly,
    ui.VIEW3D_PT_shgrain_export,
    ui.SHGRAIN_MT_assembly_presets,
    ui.SHGRAIN_OT_assembly_preset_add,
)


def register():
    # Check the library first: a missing or mismatched libshgrain.so stops registration with a
    # clear message instead of failing later inside an operator.
    _native.load(preferences.library_path_hint())
    # The operators' and the scene's properties, with lmax up to the library's limit.
    settings.install(operators.OPERATORS, _native.lmax_max())
    for cls in classes:
        bpy.utils.register_class(cls)
    bpy.types.Scene.shgrain = PointerProperty(type=settings.ShgrainSceneProperties)


def unregister():
    for cls in reversed(classes):
        bpy.utils.unregister_class(cls)
    del bpy.types.Scene.shgrain
