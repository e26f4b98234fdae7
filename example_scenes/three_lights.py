"""One glossy sphere lit by three lights 120 deg apart in azimuth: the points on top, lit by all
three, show three highlights, one more than a PLY of two lobe slots could carry."""

import os
import sys

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import _scene_kit as kit  # noqa: E402

EFFECTS = ["direct_highlights", "shadows"]

kit.black_world()
kit.floor()
kit.sphere("sphere", (0.0, 0.0, 0.8), 0.8, kit.principled("glossy", (0.2, 0.3, 0.6), 0.35))
kit.point_light("key_a", (3.2, 0.0, 3.5), energy_w=400.0, radius_m=0.1)
kit.point_light("key_b", (-1.6, 2.77, 3.5), energy_w=400.0, radius_m=0.1, color=(1.0, 0.85, 0.7))
kit.point_light("key_c", (-1.6, -2.77, 3.5), energy_w=400.0, radius_m=0.1, color=(0.75, 0.85, 1.0))
