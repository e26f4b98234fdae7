#include "metrics/image_metrics.h"

#include <gtest/gtest.h>

#include <cmath>
#include <random>

namespace lumitree {
namespace {

ImageView Flat(int w, int h, float value, float alpha = 1.0f) {
  ImageView v{w, h, std::vector<float>(3 * w * h, value), std::vector<float>(w * h, alpha)};
  return v;
}

TEST(Psnr, HandComputed) {
  // sRGB difference 0.1 everywhere: MSE 0.01, PSNR 20 dB.
  std::vector<float> a(12, 0.5f), b(12, 0.6f);
  std::vector<unsigned char> mask(4, 1);
  EXPECT_NEAR(PsnrDb(a, b, mask), 20.0, 1e-5);
  EXPECT_EQ(PsnrDb(a, a, mask), kPsnrCapDb);
  mask.assign(4, 0);
  mask[0] = 1;
  b[0] = 0.5f + 0.01f;  // only pixel 0 counts: channels differ by 0.01, 0.1, 0.1
  EXPECT_NEAR(PsnrDb(a, b, mask), -10 * std::log10((0.0001 + 0.01 + 0.01) / 3), 1e-4);
}

TEST(Ssim, HandComputedOnFlatImagesAndNoise) {
  // Flat 0.5 against flat 0.6: no variance, SSIM = (2 * 0.5 * 0.6 + C1) / (0.25 + 0.36 + C1).
  std::vector<float> a(3 * 32 * 32, 0.5f), b(a.size(), 0.6f);
  const double c1 = 1e-4;
  for (float s : SsimMap(a, b, 32, 32)) EXPECT_NEAR(s, (0.6 + c1) / (0.61 + c1), 1e-6);
  for (float s : SsimMap(a, a, 32, 32)) EXPECT_NEAR(s, 1.0f, 1e-6f);
  // Uniform noise of variance 0.2^2 / 12 on the flat image: structure term
  // C2 / (var + C2) = 9e-4 / (3.33e-3 + 9e-4) = 0.21 (the luminance term is ~1).
  std::mt19937 rng(1);
  std::uniform_real_distribution<float> u(-0.1f, 0.1f);
  for (auto& x : b) x = 0.5f + u(rng);
  double mean = 0;
  for (float s : SsimMap(a, b, 32, 32)) mean += s / 1024.0;
  EXPECT_NEAR(mean, 0.21, 0.05);
}

TEST(CompareImages, MissingSurfaceCountsAndHighlightMaskSelectsGlossyPixels) {
  ImageView truth = Flat(16, 16, 0.2f);
  ImageView render = truth;
  std::vector<float> glossy(3 * 256, 0.0f);
  // Pixel 0 is a highlight: most of its light is glossy. Render it wrong.
  glossy[0] = glossy[1] = glossy[2] = 0.15f;
  render.rgb[0] = render.rgb[1] = render.rgb[2] = 0.0f;
  auto m = CompareImages(truth, render, glossy);
  ASSERT_TRUE(m.ok()) << m.message();
  EXPECT_EQ(m->covered_pixels, 256u);
  EXPECT_EQ(m->highlight_pixels, 1u);
  ASSERT_TRUE(m->highlight_psnr_db.has_value());
  EXPECT_LT(*m->highlight_psnr_db, m->psnr_db);
  // No glossy passes: no mask, and the JSON field is left unset.
  auto no_mask = CompareImages(truth, truth, {});
  ASSERT_TRUE(no_mask.ok());
  EXPECT_FALSE(no_mask->highlight_psnr_db.has_value());
  EXPECT_EQ(no_mask->yee_fail_fraction, 0.0);
  EXPECT_NEAR(no_mask->ssim, 1.0, 1e-6);
  EXPECT_FALSE(CompareImages(truth, Flat(8, 8, 0.2f), {}).ok());
}

TEST(Yee, IdenticalPassesAndATextureChangeFails) {
  // Measured with OpenImageIO 2.4 (compare_Yee and `idiff -p` agree): two independent uniform
  // noise textures fail on 98% of pixels; but a flat 0.3 image against the same with a flat 0.9
  // block, or a checkerboard against flat grey, fail on 0 pixels. Its implementation reacts to
  // differences in texture, not in flat regions, so PSNR and SSIM carry those.
  std::mt19937 rng(4);
  std::uniform_real_distribution<float> u(0.0f, 1.0f);
  ImageView a = Flat(64, 64, 0.0f), b = a;
  for (auto& x : a.rgb) x = u(rng);
  auto same = YeeFailingPixels(a, a);
  ASSERT_TRUE(same.ok());
  EXPECT_EQ(same.value(), 0u);
  for (auto& x : b.rgb) x = u(rng);
  auto diff = YeeFailingPixels(a, b);
  ASSERT_TRUE(diff.ok());
  EXPECT_GT(diff.value(), 64u * 64u / 2);
}

}  // namespace
}  // namespace lumitree
