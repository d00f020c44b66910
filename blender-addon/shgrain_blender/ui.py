# SPDX-License-Identifier: MIT OR Apache-2.0
"""Sidebar panels of the 3D view (``N`` panel, tab "shgrain")."""

from bpy.types import Panel

from . import _native
from .operators import descriptor_key


class View3DShgrainPanel:
    """Mixin shared by the panels: where they live and when they show."""

    bl_category = "shgrain"
    bl_space_type = "VIEW_3D"
    bl_region_type = "UI"

    @classmethod
    def poll(cls, context):
        return context.mode == "OBJECT"


class VIEW3D_PT_shgrain_fit(View3DShgrainPanel, Panel):
    bl_label = "Fit SH"
    bl_idname = "VIEW3D_PT_shgrain_fit"

    def draw(self, context):
        layout = self.layout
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
            for col_name in _native.DESCRIPTOR_COLUMNS:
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

    def draw(self, context):
        layout = self.layout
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

    def draw(self, context):
        layout = self.layout
        props = context.scene.shgrain
        col = layout.column(align=True)
        col.prop(props, "assembly_source")
        if props.assembly_source == "MODEL":
            col.prop(props, "model_path")
        else:
            col.prop(props, "assembly_table_path")
        col.prop(props, "grain_count")
        col.prop(props, "assembly_seed")
        col.prop(props, "box_size")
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
        layout.operator("mesh.shgrain_generate_assembly", icon="PHYSICS")


class VIEW3D_PT_shgrain_export(View3DShgrainPanel, Panel):
    bl_label = "Export for DEM"
    bl_idname = "VIEW3D_PT_shgrain_export"
    bl_options = {"DEFAULT_CLOSED"}

    def draw(self, context):
        layout = self.layout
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
