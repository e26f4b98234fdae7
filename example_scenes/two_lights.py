"""One glossy sphere lit by two lights 120 deg apart in azimuth: the points lit by both show two
highlights in their direction quadtree."""

import os
import sys

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import _scene_kit as kit  # noqa: E402

EFFECTS = ["direct_highlights", "shadows"]

kit.black_world()
kit.floor()
kit.sphere("sphere", (0.0, 0.0, 0.8), 0.8, kit.principled("glossy", (0.2, 0.3, 0.6), 0.35))
kit.point_light("key_left", (3.0, 2.0, 3.5), energy_w=450.0, radius_m=0.1)
kit.point_light("key_right", (-0.5, -3.6, 3.5), energy_w=450.0, radius_m=0.1,
                color=(1.0, 0.85, 0.7))
