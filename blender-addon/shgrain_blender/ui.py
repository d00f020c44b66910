# SPDX-License-Identifier: MIT OR Apache-2.0
"""Sidebar panels of the 3D view (``N`` panel, tab "shgrain") and the assembly presets menu.

The panels show in every mode; outside Object Mode they are greyed (the operators need Object
Mode), so the tab does not vanish while a grain is edited.
"""

import os

import bpy
from bpy.types import Menu, Operator, Panel

from . import _native
from .operators import descriptor_key

#: The presets shipped with the add-on (``presets/assembly/*.py``).
BUNDLED_PRESETS = os.path.join(os.path.dirname(os.path.abspath(__file__)), "presets", "assembly")
PRESET_SUBDIR = os.path.join("shgrain", "assembly")


class View3DShgrainPanel:
    """Mixin shared by the panels: where they live; greyed outside Object Mode."""

    bl_category = "shgrain"
    bl_space_type = "VIEW_3D"
    bl_region_type = "UI"

    @classmethod
    def poll(cls, context):
        return True

    def draw(self, context):
        layout = self.layout
        if context.mode != "OBJECT":
            layout.label(text="Object Mode only (Tab to leave {})".format(context.mode.replace("_", " ").lower()),
                         icon="INFO")
            layout = layout.column()
            layout.enabled = False
        self.body(context, layout)


class VIEW3D_PT_shgrain_fit(View3DShgrainPanel, Panel):
    bl_label = "Fit SH"
    bl_idname = "VIEW3D_PT_shgrain_fit"

    def body(self, context, layout):
        props = context.scene.shgrain
        if _native.loaded() is None:
            layout.label(text="libshgrain is not loaded", icon="ERROR")
        col = layout.column(align=True)
        col.prop(props, "lmax")
        col.prop(props, "use_outer_shell")
        row = col.row(align=True)
        row.prop(props, "use_lanczos")
        sub = row.row()
        sub.enabled = props.use_lanczos
        sub.prop(props, "lanczos_l0", text="l0")
        row = col.row(align=True)
        row.prop(props, "make_reconstruction")
        sub = row.row()
        sub.enabled = props.make_reconstruction
        sub.prop(props, "reconstruction_resolution", text="Res")
        col.prop(props, "describe_repr")
        sub = col.row()
        sub.enabled = props.describe_repr in ("BOTH", "SH")
        sub.prop(props, "describe_oversampling")
        layout.operator("mesh.shgrain_fit", icon="MESH_UVSPHERE")
        obj = context.active_object
        if obj is None or "shgrain_coeffs" not in obj:
            return
        box = layout.box()
        box.label(text="Descriptors of {} (lmax {})".format(obj.name, obj.get("shgrain_lmax", "?")))
        reps = [r for r in _native.REPRESENTATIONS if descriptor_key(r, "volume") in obj]
        if reps:
            grid = box.grid_flow(row_major=True, columns=1 + len(reps), even_columns=False, align=True)
            grid.label(text="")
            for r in reps:
                grid.label(text=r)
            for col_name in _native.descriptor_columns():
                grid.label(text=col_name)
                for r in reps:
                    grid.label(text="{:.6g}".format(obj[descriptor_key(r, col_name)]))
        for k in ("multi_fraction", "miss_fraction", "input_volume", "input_area"):
            if "shgrain_" + k in obj:
                box.label(text="{}: {:.6g}".format(k, obj["shgrain_" + k]))


class VIEW3D_PT_shgrain_population(View3DShgrainPanel, Panel):
    bl_label = "Fit Population"
    bl_idname = "VIEW3D_PT_shgrain_population"
    bl_options = {"DEFAULT_CLOSED"}

    def body(self, context, layout):
        props = context.scene.shgrain
        col = layout.column(align=True)
        col.prop(props, "population_source")
        if props.population_source == "FILE":
            col.prop(props, "coefficients_path")
        col.prop(props, "model_kind")
        col.prop(props, "model_reduction")
        col.prop(props, "model_variance" if props.model_reduction == "VARIANCE" else "model_components")
        col.prop(props, "model_clusters")
        if props.model_clusters == "N":
            col.prop(props, "model_cluster_count")
        col.prop(props, "model_size")
        if props.model_kind in ("kde", "mkde"):
            col.prop(props, "model_folds")
        col.prop(props, "model_seed")
        col.prop(props, "model_output_path")
        layout.operator("mesh.shgrain_fit_population", icon="OUTLINER_OB_POINTCLOUD")


class VIEW3D_PT_shgrain_assembly(View3DShgrainPanel, Panel):
    bl_label = "Generate Assembly"
    bl_idname = "VIEW3D_PT_shgrain_assembly"
    bl_options = {"DEFAULT_CLOSED"}

    def body(self, context, layout):
        props = context.scene.shgrain
        row = layout.row(align=True)
        row.menu("SHGRAIN_MT_assembly_presets", text=SHGRAIN_MT_assembly_presets.bl_label)
        row.operator("shgrain.assembly_preset_add", text="", icon="ADD")
        row.operator("shgrain.assembly_preset_add", text="", icon="REMOVE").remove_active = True
        col = layout.column(align=True)
        col.prop(props, "assembly_source")
        if props.assembly_source == "MODEL":
            col.prop(props, "model_path")
        else:
            col.prop(props, "assembly_table_path")
        col.prop(props, "grain_count")
        col.prop(props, "assembly_seed")
        col.prop(props, "box_size")
        col.prop(props, "box_fit")
        col.prop(props, "grain_resolution")
        col.prop(props, "instancing")
        if props.instancing == "LINKED":
            col.prop(props, "prototype_count")
        col.prop(props, "collection_name")
        row = col.row(align=True)
        row.prop(props, "settle")
        sub = row.row()
        sub.enabled = props.settle
        sub.prop(props, "settle_frames", text="Frames")
        sub = col.column(align=True)
        sub.enabled = props.settle
        sub.prop(props, "settle_margin")
        sub.prop(props, "keep_rigid_body")
        coll = bpy.data.collections.get(props.collection_name)
        if coll is not None and "shgrain_settle_overlaps" in coll:
            box = layout.box()
            ok = coll["shgrain_settle_overlaps"] == 0 and coll["shgrain_settle_lowest"] >= -coll["shgrain_settle_tolerance"]
            box.label(text="Last settling: {} overlapping pair(s)".format(coll["shgrain_settle_overlaps"]),
                      icon="CHECKMARK" if ok else "ERROR")
            box.label(text="lowest vertex {:.3g} (tolerance −{:.3g})".format(
                coll["shgrain_settle_lowest"], coll["shgrain_settle_tolerance"]))
        layout.operator("mesh.shgrain_generate_assembly", icon="PHYSICS")


class VIEW3D_PT_shgrain_export(View3DShgrainPanel, Panel):
    bl_label = "Export for DEM"
    bl_idname = "VIEW3D_PT_shgrain_export"
    bl_options = {"DEFAULT_CLOSED"}

    def body(self, context, layout):
        props = context.scene.shgrain
        col = layout.column(align=True)
        col.prop(props, "collection_name")
        col.prop(props, "dem_format")
        col.prop(props, "dem_spheres")
        col.prop(props, "dem_voxels")
        col.prop(props, "dem_density")
        col.prop(props, "dem_steps")
        col.prop(props, "dem_output_dir")
        layout.operator("mesh.shgrain_export_dem", icon="EXPORT")


class SHGRAIN_MT_assembly_presets(Menu):
    """Assembly presets: the add-on's (``presets/assembly``) and the user's own."""

    bl_label = "Assembly presets"
    preset_subdir = PRESET_SUBDIR
    preset_operator = "script.execute_preset"

    def draw(self, context):
        dirs = [BUNDLED_PRESETS] + bpy.utils.preset_paths(self.preset_subdir)
        self.path_menu(dirs, self.preset_operator, props_default={"menu_idname": self.bl_idname},
                       filter_ext=lambda ext: ext.lower() == ".py")


#: The settings an assembly preset stores.
PRESET_VALUES = ["shgrain." + k for k in (
    "grain_count", "box_size", "box_fit", "grain_resolution", "instancing", "prototype_count", "settle",
    "settle_frames", "settle_margin", "keep_rigid_body")]


def _preset_add_class():
    from bl_operators.presets import AddPresetBase

    class SHGRAIN_OT_assembly_preset_add(AddPresetBase, Operator):
        """Save the assembly settings as a preset, or remove the active one"""

        bl_idname = "shgrain.assembly_preset_add"
        bl_label = "Add Assembly Preset"
        preset_menu = "SHGRAIN_MT_assembly_presets"
        preset_defines = ["shgrain = bpy.context.scene.shgrain"]
        preset_values = PRESET_VALUES
        preset_subdir = PRESET_SUBDIR

    return SHGRAIN_OT_assembly_preset_add


SHGRAIN_OT_assembly_preset_add = _preset_add_class()
