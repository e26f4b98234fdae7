"""lumitree: capture ring datasets with Cycles and compare view-dependent point models.

Blender before 4.2 reads `bl_info`; 4.2 and later read blender_manifest.toml beside this file.
"""

bl_info = {
    "name": "lumitree",
    "author": "lumitree engineers",
    "version": (0, 1, 0),
    "blender": (3, 4, 0),
    "location": "3D Viewport > Sidebar > lumitree",
    "description": "Render camera-ring datasets and compare view-dependent point models",
    "category": "Render",
}


def register():
    from . import ui
    ui.register()


def unregister():
    from . import ui
    ui.unregister()
