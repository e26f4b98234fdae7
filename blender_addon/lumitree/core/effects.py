"""Which light paths a capture traces, decided by the effects a scene declares (README.md,
"Capture").

A scene declares the effects it is about; everything else is switched off so the render spends
no time on light nobody models. Direct lighting (the diffuse colour and direct highlights) is
always traced: it is what every lumitree model represents.
"""

from __future__ import annotations

from dataclasses import dataclass, asdict
from typing import Dict, Iterable, List

# Effect name -> what it means, as written into the dataset's `lumitree.effects` block.
KNOWN_EFFECTS: Dict[str, str] = {
    "direct_highlights": "specular reflection of the lights (always traced)",
    "shadows": "lights are occluded by geometry",
    "diffuse_interreflection": "light bounced diffusely between surfaces",
    "glossy_interreflection": "surfaces mirrored in glossy surfaces",
    "transmission": "light refracted through transmissive materials",
    "caustics": "light focused by glossy or refractive paths onto diffuse surfaces",
    "environment_light": "the world (a sky or an environment map) lights the scene, and glossy "
                         "surfaces reflect it (direct light: traced whenever the world emits)",
    "sensor_8bit": "an 8-bit sensor: colour clipped to [0, 1] and quantised to 8-bit sRGB "
                   "(after rendering), which makes the thesis's saturated plateaus",
}

DEFAULT_EFFECTS = ("direct_highlights", "shadows")


@dataclass(frozen=True)
class LightPaths:
    """The Cycles settings that follow from the effects (names as in `scene.cycles`)."""
    max_bounces: int
    diffuse_bounces: int
    glossy_bounces: int
    transmission_bounces: int
    volume_bounces: int
    transparent_max_bounces: int
    caustics_reflective: bool
    caustics_refractive: bool
    cast_shadows: bool  # per light: `light.cycles.cast_shadow` (3.x) / `light.use_shadow`

    def as_dict(self) -> Dict[str, object]:
        return asdict(self)


def normalise_effects(effects: Iterable[str]) -> List[str]:
    """Validated, de-duplicated, sorted effect names, always including direct_highlights."""
    chosen = {"direct_highlights"}
    for name in effects:
        name = name.strip()
        if not name:
            continue
        if name not in KNOWN_EFFECTS:
            raise ValueError(f"unknown effect {name!r}; known: {', '.join(sorted(KNOWN_EFFECTS))}")
        chosen.add(name)
    return sorted(chosen)


def light_paths_for(effects: Iterable[str]) -> LightPaths:
    e = set(normalise_effects(effects))
    diffuse = 2 if "diffuse_interreflection" in e else 0
    glossy = 2 if "glossy_interreflection" in e else 0
    transmission = 8 if "transmission" in e else 0
    # Transparent bounces only matter for alpha-blended materials; none of ours use them, but a
    # transmission scene may (glass with alpha), so give it the same budget.
    transparent = 8 if "transmission" in e else 0
    return LightPaths(
        max_bounces=max(diffuse, glossy, transmission),
        diffuse_bounces=diffuse,
        glossy_bounces=glossy,
        transmission_bounces=transmission,
        volume_bounces=0,
        transparent_max_bounces=transparent,
        caustics_reflective="caustics" in e,
        caustics_refractive="caustics" in e,
        cast_shadows="shadows" in e,
    )


def quantise_8bit_srgb(linear):
    """The sensor_8bit effect on linear colour values (numpy array or float): clip to [0, 1],
    encode sRGB, round to 1/255, decode back to linear. NaN becomes 0, so a simulated sensor never
    writes NaN."""
    import numpy as np

    x = np.clip(np.nan_to_num(np.asarray(linear, dtype=np.float64)), 0.0, 1.0)
    encoded = np.where(x <= 0.0031308, 12.92 * x, 1.055 * np.power(x, 1.0 / 2.4) - 0.055)
    code = np.round(encoded * 255.0) / 255.0
    return np.where(code <= 0.04045, code / 12.92, np.power((code + 0.055) / 1.055, 2.4))
