"""Matte objects only: nothing changes with the viewing direction, so `auto` should store almost
no lobes."""

import os
import sys

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import _scene_kit as kit  # noqa: E402
import bpy  # noqa: E402

EFFECTS = ["shadows"]

kit.black_world()
kit.floor()
kit.sphere("matte_sphere", (-0.6, 0.0, 0.5), 0.5,
           kit.matte("matte_red", (0.7, 0.2, 0.15)))
bpy.ops.mesh.primitive_cube_add(size=0.8, location=(0.7, 0.3, 0.4))
cube = bpy.context.active_object
cube.name = "matte_cube"
cube.data.materials.append(kit.matte("matte_blue", (0.15, 0.3, 0.7)))
kit.point_light("key", (2.0, -3.0, 4.0), energy_w=500.0, radius_m=0.1)
