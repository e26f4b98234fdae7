"""Two glossy spheres on a matte floor under one rectangular area light.

The light (1.2 m x 0.6 m, 300 W) hangs to one side and is tilted towards the spheres, so the floor
darkens away from where it faces as well as with distance (a flat emitter's cosine), and the
sharper sphere shows the rectangle's reflection."""

import os
import sys

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import _scene_kit as kit  # noqa: E402

EFFECTS = ["direct_highlights", "shadows"]

kit.black_world()
kit.floor()
kit.sphere("sphere_r0.35", (-0.6, 0.0, 0.45), 0.45,
           kit.principled("glossy_r0.35", (0.7, 0.15, 0.1), 0.35))
kit.sphere("sphere_r0.18", (0.6, 0.2, 0.45), 0.45,
           kit.principled("glossy_r0.18", (0.1, 0.3, 0.7), 0.18))
kit.area_light("softbox", (-2.0, -2.5, 2.8), (0.0, 0.0, 0.3), energy_w=300.0,
               size_m=(1.2, 0.6))
