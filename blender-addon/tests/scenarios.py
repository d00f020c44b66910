# SPDX-License-Identifier: MIT OR Apache-2.0
"""Scenarios run by driver.py inside a Blender host; each returns a dict for the JSON report
and raises on a failed check."""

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
