"""lumitree: capture ring datasets with Cycles and compare view-dependent point models.

Blender before 4.2 reads `bl_info`; 4.2 and later read blender_manifest.toml beside this file.
"""

bl_info = {
    "name": "lumitree",
    "author": "lumitree engineers",
    "version": (0, 1, 0),
    "blender": (3, 4, 0),
    "location": "3D Viewport > Sidebar > lumitree; File > Import > lumitree Model",
    "description": "Render camera-ring datasets and compare view-dependent point models",
    "category": "Render",
}


# Registration order: preferences, then property groups before the panels that show them.
_MODULE_NAMES = ("preferences", "ui", "ui_compare", "ops_import", "ops_compare", "ops_reconstruct")


def _modules():
    import importlib
    return [importlib.import_module(f"{__name__}.{n}") for n in _MODULE_NAMES]


def all_classes():
    return [cls for m in _modules() for cls in getattr(m, "classes", ())]


def register():
    import bpy
    for m in _modules():
        for cls in getattr(m, "classes", ()):
            bpy.utils.register_class(cls)
        if hasattr(m, "register"):
            m.register()


def unregister():
    import bpy
    for m in reversed(_modules()):
        if hasattr(m, "unregister"):
            m.unregister()
        for cls in reversed(getattr(m, "classes", ())):
            bpy.utils.unregister_class(cls)
