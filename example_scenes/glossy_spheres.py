"""The default scene: four spheres from broad to sharp highlights on a matte floor, one light.

Roughness 0.55, 0.40, 0.30, 0.22 give Phong-equivalent exponents of about 9, 33, 104 and 359
(n ~ 0.84 / r^4, native/README.md, "Numerics"), so a sweep sees lobes a ring of 64 views resolves
and lobes it cannot."""

import os
import sys

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import _scene_kit as kit  # noqa: E402

EFFECTS = ["direct_highlights", "shadows"]

kit.black_world()
kit.floor()
colors = [(0.8, 0.1, 0.1), (0.1, 0.6, 0.1), (0.1, 0.2, 0.8), (0.7, 0.6, 0.1)]
for i, (roughness, color) in enumerate(zip((0.55, 0.40, 0.30, 0.22), colors)):
    x = -1.5 + i * 1.0
    kit.sphere(f"sphere_r{roughness:.2f}", (x, 0.0, 0.4), 0.4,
               kit.principled(f"glossy_r{roughness:.2f}", color, roughness))
kit.point_light("key", (2.0, -3.0, 4.0), energy_w=500.0, radius_m=0.1)
