#include "metrics/image_metrics.h"

#include <cmath>

#include "util/color.h"

namespace lumitree {
namespace {

std::vector<float> SrgbOverBlack(const ImageView& v) {
  std::vector<float> out(v.rgb.size());
  for (size_t i = 0; i < v.rgb.size(); ++i) out[i] = LinearToSrgb(v.rgb[i]);
  return out;
}

// Separable Gaussian blur of one channel, clamped at the borders.
std::vector<double> Blur(const std::vector<double>& src, int w, int h) {
  constexpr int kRadius = 5;  // 11 taps
  constexpr double kSigma = 1.5;
  double kernel[2 * kRadius + 1];
  double sum = 0.0;
  for (int k = -kRadius; k <= kRadius; ++k)
    sum += kernel[k + kRadius] = std::exp(-k * k / (2 * kSigma * kSigma));
  for (double& k : kernel) k /= sum;
  std::vector<double> tmp(src.size()), out(src.size());
  for (int y = 0; y < h; ++y) {
    for (int x = 0; x < w; ++x) {
      double acc = 0.0;
      for (int k = -kRadius; k <= kRadius; ++k)
        acc += kernel[k + kRadius] * src[y * w + std::clamp(x + k, 0, w - 1)];
      tmp[y * w + x] = acc;
    }
  }
  for (int y = 0; y < h; ++y) {
    for (int x = 0; x < w; ++x) {
      double acc = 0.0;
      for (int k = -kRadius; k <= kRadius; ++k)
        acc += kernel[k + kRadius] * tmp[std::clamp(y + k, 0, h - 1) * w + x];
      out[y * w + x] = acc;
    }
  }
  return out;
}

}  // namespace

double PsnrDb(const std::vector<float>& a, const std::vector<float>& b,
              const std::vector<unsigned char>& mask) {
  double se = 0.0;
  size_t count = 0;
  for (size_t p = 0; p < mask.size(); ++p) {
    if (!mask[p]) continue;
    for (int c = 0; c < 3; ++c) {
      const double d = a[3 * p + c] - b[3 * p + c];
      se += d * d;
    }
    count += 3;
  }
  if (count == 0) return 0.0;
  const double mse = se / static_cast<double>(count);
  if (mse <= std::pow(10.0, -kPsnrCapDb / 10.0)) return kPsnrCapDb;
  return -10.0 * std::log10(mse);
}

std::vector<float> SsimMap(const std::vector<float>& a, const std::vector<float>& b, int w, int h) {
  const size_t n = static_cast<size_t>(w) * h;
  constexpr double c1 = 0.01 * 0.01, c2 = 0.03 * 0.03;  // (K L)^2 with L = 1
  std::vector<float> out(n, 0.0f);
  std::vector<double> x(n), y(n), xx(n), yy(n), xy(n);
  for (int c = 0; c < 3; ++c) {
    for (size_t p = 0; p < n; ++p) {
      x[p] = a[3 * p + c];
      y[p] = b[3 * p + c];
      xx[p] = x[p] * x[p];
      yy[p] = y[p] * y[p];
      xy[p] = x[p] * y[p];
    }
    const auto mx = Blur(x, w, h), my = Blur(y, w, h);
    const auto sxx = Blur(xx, w, h), syy = Blur(yy, w, h), sxy = Blur(xy, w, h);
    for (size_t p = 0; p < n; ++p) {
      const double vx = sxx[p] - mx[p] * mx[p], vy = syy[p] - my[p] * my[p];
      const double cov = sxy[p] - mx[p] * my[p];
      const double s = ((2 * mx[p] * my[p] + c1) * (2 * cov + c2)) /
                       ((mx[p] * mx[p] + my[p] * my[p] + c1) * (vx + vy + c2));
      out[p] += static_cast<float>(s / 3.0);
    }
  }
  return out;
}

Result<ViewMetrics> CompareImages(const ImageView& truth, const ImageView& render,
                                  const std::vector<float>& truth_glossy) {
  if (truth.width != render.width || truth.height != render.height) {
    return Status::Error("size " + std::to_string(render.width) + "x" +
                         std::to_string(render.height) + " differs from the truth's " +
                         std::to_string(truth.width) + "x" + std::to_string(truth.height));
  }
  const size_t n = static_cast<size_t>(truth.width) * truth.height;
  std::vector<unsigned char> covered(n), highlight(n);
  ViewMetrics m;
  for (size_t p = 0; p < n; ++p) {
    covered[p] = truth.alpha[p] >= 0.5f || render.alpha[p] > 0.0f;
    m.covered_pixels += covered[p];
    if (!truth_glossy.empty() && covered[p]) {
      const Eigen::Vector3f g(truth_glossy[3 * p], truth_glossy[3 * p + 1],
                              truth_glossy[3 * p + 2]);
      const Eigen::Vector3f t(truth.rgb[3 * p], truth.rgb[3 * p + 1], truth.rgb[3 * p + 2]);
      const float lum = Rec709Luminance(t);
      // 1e-4: below this the pixel is black to 8-bit sRGB (code value < 1) and its share is noise.
      highlight[p] = lum > 1e-4f && Rec709Luminance(g) >= kHighlightShare * lum;
      m.highlight_pixels += highlight[p];
    }
  }
  const auto a = SrgbOverBlack(truth), b = SrgbOverBlack(render);
  m.psnr_db = PsnrDb(a, b, covered);
  if (m.highlight_pixels > 0) m.highlight_psnr_db = PsnrDb(a, b, highlight);
  const auto ssim = SsimMap(a, b, truth.width, truth.height);
  double sum = 0.0;
  for (size_t p = 0; p < n; ++p) {
    if (covered[p]) sum += ssim[p];
  }
  m.ssim = m.covered_pixels ? sum / static_cast<double>(m.covered_pixels) : 1.0;
  auto fails = YeeFailingPixels(truth, render);
  if (!fails.ok()) return fails.status();
  m.yee_fail_fraction =
      m.covered_pixels ? static_cast<double>(fails.value()) / m.covered_pixels : 0.0;
  return m;
}

}  // namespace lumitree
