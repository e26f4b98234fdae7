"""Textures under a highlight: a checkered matte floor and two glossy spheres whose base colour is
a checker texture, one point light. Every texture edge is a colour edge inside some leaves, and
the spheres' highlight moves across the texture as the view changes."""

import os
import sys

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import _scene_kit as kit  # noqa: E402

EFFECTS = ["direct_highlights", "shadows"]

kit.black_world()
floor = kit.floor()
floor.data.materials[0] = kit.checker_matte("floor_checker", (0.65, 0.65, 0.6), (0.2, 0.25, 0.3),
                                            scale=6.0)
kit.sphere("checker_sphere", (-0.6, 0.0, 0.5), 0.5,
           kit.checker_principled("glossy_checker", (0.8, 0.15, 0.1), (0.9, 0.8, 0.2), 0.3,
                                  scale=4.0))
kit.sphere("stripe_sphere", (0.7, 0.3, 0.4), 0.4,
           kit.checker_principled("glossy_tiles", (0.1, 0.3, 0.8), (0.8, 0.8, 0.8), 0.25,
                                  scale=3.0))
kit.point_light("key", (2.0, -3.0, 4.0), energy_w=500.0, radius_m=0.1)
