// The bounds that fits hold their parameters to (native/README.md, "Numerics"), in one place:
// the clamps before and after a solve, ceres::Problem's parameter bounds and --help read these.
#pragma once

namespace lumitree {

inline constexpr double kMinExponent = 1.0;
// Per-point lobes: the tests reach 1e4; the bound leaves room above, so that a lobe of 1e4 is
// never fitted against its bound.
inline constexpr double kMaxLobeExponent = 2e4;
// Scene materials (scene/material_fit.h). A sharper material than this is refined as a light
// with a size instead (scene/light_refine.h), which is why the two caps differ.
inline constexpr double kMaxMaterialExponent = 1e4;
// A scene material whose fitted lobe is broader than this (Phong half-width 31 degrees) stays
// diffuse: so broad a lobe is a diffuse surface brightening towards grazing angles (Principled
// BSDF's diffuse term, a rough specular floor), not a highlight. Measured at 128 px: as specular,
// such a floor cost outdoor_sun_sky 0.9 dB and three_lights 0.9 dB of whole-image PSNR.
inline constexpr double kMinMaterialExponent = 5.0;
// A sample within this of the sensor's clip level (fit/terms.h) counts as clipped: float
// rounding of a value the sensor wrote as exactly the level.
inline constexpr double kClipTolerance = 1e-6;
// A lobe centre moves at most this far from its estimate in the tangent plane: tan(63 deg).
inline constexpr double kMaxCentreTangentOffset = 2.0;
// A lobe's colour above the background, per-point or a material's (linear RGB). A mirror's
// highlight reaches about 20 (sharp_highlight); without a cap, a sharp peak that only saturated
// views saw has nothing to bound it from above.
inline constexpr double kMaxSpecularRgb = 100.0;

}  // namespace lumitree
