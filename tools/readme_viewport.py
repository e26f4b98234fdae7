"""Inside Blender under Xvfb (see tools/readme-viewport): import a model, look through dataset
cameras in Material Preview (Eevee) and screenshot each view. Usage, after `--`:
    PLY DATASET OUT_PREFIX CAMERA [CAMERA ...]"""
import os
import sys

import bpy

here = os.path.dirname(os.path.abspath(__file__))
sys.path.insert(0, os.path.join(here, "..", "blender_addon"))
import lumitree  # noqa: E402

args = sys.argv[sys.argv.index("--") + 1:]
ply, dataset, prefix, cameras = args[0], args[1], args[2], args[3:]
# Eevee compiles the live material in the background; llvmpipe takes many seconds.
COMPILE_WAIT_S = 25.0


def start():
    lumitree.register()
    for o in list(bpy.data.objects):
        bpy.data.objects.remove(o)
    bpy.ops.lumitree.import_model(filepath=ply, display="DISCS")
    bpy.ops.lumitree.import_cameras(dataset=dataset)
    scene = bpy.context.scene
    world = bpy.data.worlds.new("black")
    world.color = (0.0, 0.0, 0.0)
    scene.world = world
    scene.view_settings.view_transform = "Standard"
    win = bpy.context.window_manager.windows[0]
    area = next(a for a in win.screen.areas if a.type == "VIEW_3D")
    region = next(r for r in area.regions if r.type == "WINDOW")
    with bpy.context.temp_override(window=win, area=area, region=region):
        bpy.ops.screen.screen_full_area(use_hide_panels=True)
    look(0)


def view3d():
    win = bpy.context.window_manager.windows[0]
    return next(a for a in win.screen.areas if a.type == "VIEW_3D").spaces.active


def look(k):
    bpy.context.scene.camera = bpy.data.objects[cameras[k]]
    space = view3d()
    space.shading.type = "MATERIAL"
    space.shading.use_scene_world = True
    space.overlay.show_overlays = False
    space.show_gizmo = False
    space.region_3d.view_perspective = "CAMERA"
    space.region_3d.view_camera_zoom = 29
    space.region_3d.view_camera_offset = (0.0, 0.0)
    bpy.app.timers.register(lambda: shoot(k), first_interval=COMPILE_WAIT_S if k == 0 else 3.0)


def shoot(k):
    bpy.ops.screen.screenshot(filepath=f"{prefix}_{k}.png")
    if k + 1 < len(cameras):
        look(k + 1)
    else:
        bpy.ops.wm.quit_blender()


bpy.app.timers.register(start, first_interval=1.0)
