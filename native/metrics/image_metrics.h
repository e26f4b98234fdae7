// Image metrics (README.md, "Metrics") of a rendered view against the Cycles ground truth.
//
// Both images are composited over black and sRGB-encoded (clamped to [0, 1]). "Covered" pixels are
// those where either image shows a surface (truth alpha >= 0.5, or the render drew a leaf), so
// both missing and spurious surface count as error.
//  * PSNR (dB) over the covered pixels' sRGB channels, peak 1; capped at kPsnrCapDb for a perfect
//    match so that JSON never holds infinity.
//  * SSIM (Wang et al. 2004): Gaussian window sigma 1.5 px (11 taps), C1 = 0.01^2, C2 = 0.03^2, per
//    sRGB channel, averaged over the covered pixels and the channels.
//  * Highlight PSNR: PSNR over the highlight mask, the covered pixels whose Cycles glossy light
//    (GlossDir + GlossInd) is at least kHighlightShare of the pixel's luminance. Unset when the
//    view has no such pixel.
//  * Yee's perceptual metric (OpenImageIO's compare_Yee on the linear images, its default 100
//    cd/m^2 and 45 deg field of view): the fraction of covered pixels that fail.
#pragma once

#include <optional>
#include <vector>

#include "util/status.h"

namespace lumitree {

inline constexpr double kPsnrCapDb = 100.0;
inline constexpr float kHighlightShare = 0.2f;

struct ImageView {
  int width = 0;
  int height = 0;
  std::vector<float> rgb;    // linear, premultiplied by alpha, 3 per pixel
  std::vector<float> alpha;  // 1 per pixel
};

struct ViewMetrics {
  double psnr_db = 0.0;
  double ssim = 0.0;
  std::optional<double> highlight_psnr_db;
  double yee_fail_fraction = 0.0;
  size_t covered_pixels = 0;
  size_t highlight_pixels = 0;
};

// `truth_glossy` may be empty (no highlight mask then).
Result<ViewMetrics> CompareImages(const ImageView& truth, const ImageView& render,
                                  const std::vector<float>& truth_glossy);

// The pieces, exposed for tests.
double PsnrDb(const std::vector<float>& a, const std::vector<float>& b,
              const std::vector<unsigned char>& mask);  // 3 channels per pixel
std::vector<float> SsimMap(const std::vector<float>& a, const std::vector<float>& b, int width,
                           int height);  // 3 channels per pixel in, one value per pixel out
// Number of pixels that fail Yee's test, or an error from OpenImageIO.
Result<size_t> YeeFailingPixels(const ImageView& a, const ImageView& b);

}  // namespace lumitree
