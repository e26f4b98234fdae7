"""Outdoors: a rough Principled ground and glossy spheres, one of them near-mirror, under a sun
(0.53 deg across) and a uniform blue sky. The sun's highlights are sharp; the sky's reflection is
a broad, direction-dependent glow that no point light explains."""

import os
import sys

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import _scene_kit as kit  # noqa: E402

EFFECTS = ["direct_highlights", "shadows", "environment_light"]

kit.sky_world((0.30, 0.42, 0.65), strength=0.6)
ground = kit.floor()
ground.data.materials[0] = kit.principled("ground_rough", (0.35, 0.33, 0.28), 0.7)
kit.sphere("glossy_red", (-0.7, 0.3, 0.5), 0.5, kit.principled("glossy_red", (0.7, 0.1, 0.08), 0.3))
kit.sphere("glossy_blue", (0.6, -0.4, 0.4), 0.4,
           kit.principled("glossy_blue", (0.1, 0.2, 0.7), 0.2))
kit.sphere("mirror_ball", (0.3, 0.7, 0.3), 0.3,
           kit.principled("near_mirror", (0.8, 0.8, 0.8), 0.04))
kit.sun("sun", elevation_deg=40.0, azimuth_deg=-60.0, strength=3.0)
