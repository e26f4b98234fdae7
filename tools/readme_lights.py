"""Inside Blender under Xvfb: an example scene (its lights the truth) with an imported model and
the markers of the lights it estimated, overlays on, looking at one true light from in front of
it, so that its outline and the estimate's lie one over the other. Usage:
    xvfb-run -a -s "-screen 0 1280x800x24" blender BLANK.blend --python tools/readme_lights.py \
        -- SCENE.py MODEL.ply LIGHT OUT.png
(BLANK.blend: an empty file saved by Blender, so that no splash screen opens.)"""
import os
import runpy
import sys

import bpy
from mathutils import Vector

here = os.path.dirname(os.path.abspath(__file__))
sys.path.insert(0, os.path.join(here, "..", "blender_addon"))
import lumitree  # noqa: E402

scene_script, ply, light_name, out = sys.argv[sys.argv.index("--") + 1:]


def view3d_space():
    win = bpy.context.window_manager.windows[0]
    return next(a for a in win.screen.areas if a.type == "VIEW_3D").spaces.active


def start():
    lumitree.register()
    for o in list(bpy.data.objects):
        bpy.data.objects.remove(o)
    runpy.run_path(scene_script)
    bpy.ops.lumitree.import_model(filepath=ply, display="DISCS")
    win = bpy.context.window_manager.windows[0]
    area = next(a for a in win.screen.areas if a.type == "VIEW_3D")
    region = next(r for r in area.regions if r.type == "WINDOW")
    with bpy.context.temp_override(window=win, area=area, region=region):
        bpy.ops.screen.screen_full_area(use_hide_panels=True)
    space = view3d_space()
    space.shading.type = "SOLID"
    space.overlay.show_overlays = True
    r3d = space.region_3d
    r3d.view_perspective = "PERSP"
    truth = bpy.data.objects[light_name]
    target = truth.matrix_world.translation
    # From 3 m in front of the light, along the way it shines, and a little above.
    shines = truth.matrix_world.to_3x3() @ Vector((0.0, 0.0, -1.0))
    eye = target + 3.0 * shines + Vector((0.0, 0.0, 0.8))
    r3d.view_location = target
    r3d.view_rotation = (target - eye).to_track_quat("-Z", "Y")
    r3d.view_distance = 3.2
    # The estimates are drawn selected (orange), the truth not (black).
    for o in bpy.data.objects:
        o.select_set("lumitree_estimated_light" in o.keys())
    bpy.app.timers.register(shoot, first_interval=3.0)


def shoot():
    bpy.ops.screen.screenshot(filepath=out)
    for o in bpy.data.objects:
        if o.type == "LIGHT":
            x_axis = o.matrix_world.to_3x3() @ Vector((1.0, 0.0, 0.0))
            print(f"readme_lights: {o.name}: {o.data.type} {getattr(o.data, 'shape', '')} "
                  f"{o.data.size:.3f} x {getattr(o.data, 'size_y', 0.0):.3f}, local X "
                  f"({x_axis.x:.3f}, {x_axis.y:.3f}, {x_axis.z:.3f})")
    bpy.ops.wm.quit_blender()
    return None


bpy.app.timers.register(start, first_interval=1.0)
