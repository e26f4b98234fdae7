"""Two glossy spheres on a matte floor under one spot light.

The spot (a 50 degree cone, blend 0.15, 600 W) hangs high to one side and is aimed between the
spheres: the floor it lights is an ellipse with a soft rim, dark beyond it though nothing
shadows it, which a point light cannot explain and a cone can."""

import os
import sys

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import _scene_kit as kit  # noqa: E402

EFFECTS = ["direct_highlights", "shadows"]

kit.black_world()
kit.floor()
kit.sphere("sphere_r0.30", (-0.6, 0.0, 0.45), 0.45,
           kit.principled("glossy_r0.30", (0.7, 0.15, 0.1), 0.30))
kit.sphere("sphere_r0.20", (0.6, 0.2, 0.45), 0.45,
           kit.principled("glossy_r0.20", (0.1, 0.3, 0.7), 0.20))
kit.spot_light("spot", (-1.8, -1.6, 3.6), (0.0, 0.0, 0.3), energy_w=600.0, spot_size_deg=50.0,
               spot_blend=0.15)
