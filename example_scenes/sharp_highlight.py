"""A near-mirror sphere (roughness 0.05, Phong-equivalent exponent ~1e5): its highlight is far
narrower than the spacing of the ring cameras, which only a model consistent across points can
predict in a test view (README.md, "Methods": `global`)."""

import os
import sys

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import _scene_kit as kit  # noqa: E402

EFFECTS = ["direct_highlights", "shadows"]

kit.black_world()
kit.floor()
kit.sphere("sphere", (0.0, 0.0, 0.7), 0.7, kit.principled("sharp", (0.1, 0.1, 0.12), 0.05))
# A larger light so that the mirror image of it is a visible disc, not a single pixel.
kit.point_light("key", (2.0, -3.0, 4.0), energy_w=500.0, radius_m=0.3)
