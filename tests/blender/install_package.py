"""Installs the archive tools/package-addon built into a throw-away user folder, enables it and
checks that its operators registered:
    blender -b --factory-startup --python tests/blender/install_package.py -- ZIP
Run with BLENDER_USER_SCRIPTS / BLENDER_USER_EXTENSIONS set to temporary folders."""
import sys

import bpy

archive = sys.argv[sys.argv.index("--") + 1]
if bpy.app.version >= (4, 2, 0):
    bpy.ops.extensions.package_install_files(filepath=archive, repo="user_default",
                                             enable_on_install=True)
    module = "bl_ext.user_default.lumitree"
else:
    bpy.ops.preferences.addon_install(filepath=archive)
    bpy.ops.preferences.addon_enable(module="lumitree")
    module = "lumitree"
ok = module in bpy.context.preferences.addons and hasattr(bpy.types, "LUMITREE_OT_import_model")
print(f"install_package: Blender {bpy.app.version_string}: {archive}: "
      f"{'enabled' if ok else 'NOT enabled'} as {module}")
sys.exit(0 if ok else 1)
