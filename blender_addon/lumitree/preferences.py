"""Add-on preferences: where the lumitree executable is."""

import os

import bpy
from bpy.props import StringProperty

# From a checkout (tools/blender), the executable tools/setup builds sits at build/bin/lumitree.
_CHECKOUT_EXE = os.path.normpath(os.path.join(os.path.dirname(__file__), "..", "..", "build",
                                              "bin", "lumitree"))


def default_executable() -> str:
    return _CHECKOUT_EXE if os.path.isfile(_CHECKOUT_EXE) else "lumitree"


class LUMITREE_AP_preferences(bpy.types.AddonPreferences):
    bl_idname = __package__

    executable: StringProperty(
        name="lumitree Executable", subtype="FILE_PATH", default="",
        description="Path to build/bin/lumitree; empty: the checkout's build, else PATH")

    def draw(self, context):
        self.layout.prop(self, "executable")
        self.layout.label(text=f"In use: {executable(context)}")


def executable(context) -> str:
    addon = context.preferences.addons.get(__package__)
    path = addon.preferences.executable if addon is not None else ""
    return bpy.path.abspath(path) if path else default_executable()


classes = (LUMITREE_AP_preferences,)
