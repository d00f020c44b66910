# SPDX-License-Identifier: MIT OR Apache-2.0
"""Add-on preferences: where libshgrain.so is, and the library version found."""

import bpy
from bpy.props import StringProperty
from bpy.types import AddonPreferences

from . import _native


def library_path_hint():
    """The library path the user set in the preferences, or ``""``.

    Read before the preferences class is registered (at enable time), so failures to reach the
    stored preferences simply mean "no hint".
    """
    try:
        prefs = bpy.context.preferences.addons[__package__].preferences
        return bpy.path.abspath(prefs.library_path) if prefs.library_path else ""
    except (KeyError, AttributeError):
        return ""


class ShgrainPreferences(AddonPreferences):
    bl_idname = __package__

    library_path: StringProperty(
        name="Library",
        description=(
            "Path of libshgrain.so to use instead of the one shipped in the add-on "
            "(takes effect when the add-on is enabled again)"
        ),
        subtype="FILE_PATH",
        default="",
    )

    def draw(self, context):
        layout = self.layout
        layout.prop(self, "library_path")
        lib = _native.loaded()
        if lib is None:
            layout.label(text="libshgrain is not loaded", icon="ERROR")
        else:
            layout.label(text="libshgrain {} (ABI {}) from {}".format(lib.version, lib.abi, lib.path))
