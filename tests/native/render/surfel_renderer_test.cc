#include "render/surfel_renderer.h"

#include <gtest/gtest.h>

#include <random>

#include "appearance/diffuse_appearance.h"

namespace lumitree {
namespace {

// Camera at the origin looking down -Z, 8 x 8 px, f = 8 px.
PinholeCamera Camera() {
  PinholeCamera c;
  c.width_px = c.height_px = 8;
  c.fl_x_px = c.fl_y_px = 8.0;
  c.cx_px = c.cy_px = 4.0;
  return c;
}

// Leaves whose surfels face the camera (+Z) and cover their voxel's square.
Model Diffuse(std::vector<Eigen::Vector3f> pos, std::vector<Eigen::Vector3f> rgb, double voxel) {
  Model m;
  m.voxel_m = voxel;
  m.surfels = Surfels(voxel);
  const float half = static_cast<float>(voxel / 2);
  for (size_t i = 0; i < pos.size(); ++i) {
    m.surfels.Add({Eigen::Vector3f::UnitZ(), 0, Eigen::Vector4f(-half, half, -half, half)});
  }
  m.position_m = std::move(pos);
  m.background_rgb = std::move(rgb);
  m.appearance = std::make_unique<DiffuseAppearance>();
  return m;
}

TEST(SurfelRenderer, LeafLandsOnItsProjectedPixelWithItsFootprint) {
  // A leaf at camera (x, y, z) = (0.1875, 0.0625, -1) projects to (4 + 1.5, 4 - 0.5) = (5.5, 3.5):
  // the centre of pixel (5, 3). Voxel 0.125 m at 1 m with f = 8: 1 px wide.
  const Model m = Diffuse({{0.1875f, 0.0625f, -1.0f}}, {{1, 0, 0}}, 0.125);
  RenderOptions o;
  o.fill_pinholes = false;
  const RenderedView v = RenderView(m, Camera(), o);
  for (int p = 0; p < 64; ++p) {
    EXPECT_EQ(v.image.rgba[4 * p + 3], p == 3 * 8 + 5 ? 1.0f : 0.0f) << p;
  }
  EXPECT_FLOAT_EQ(v.depth_m[3 * 8 + 5], 1.0f);
  // Twice the voxel: a 2 x 2 block? No: half-width 1 px around the centre 5.5 covers centres 4.5,
  // 5.5 and 6.5 -> 3 x 3 pixels.
  const Model big = Diffuse({{0.1875f, 0.0625f, -1.0f}}, {{1, 0, 0}}, 0.25);
  const RenderedView vb = RenderView(big, Camera(), o);
  int covered = 0;
  for (int p = 0; p < 64; ++p) covered += vb.image.rgba[4 * p + 3] > 0;
  EXPECT_EQ(covered, 9);
}

TEST(SurfelRenderer, NearerLeafWinsAndBehindCameraIsSkipped) {
  const Model m =
      Diffuse({{0, 0, -2}, {0, 0, -1}, {0, 0, 1}}, {{1, 0, 0}, {0, 1, 0}, {0, 0, 1}}, 0.5);
  const RenderedView v = RenderView(m, Camera(), {});
  const size_t p = 4 * 8 + 4;
  EXPECT_EQ(v.image.rgba[4 * p + 1], 1.0f);  // green: the leaf at 1 m
  EXPECT_FLOAT_EQ(v.depth_m[p], 1.0f);
}

TEST(SurfelRenderer, FillsAPinholeButNotTheBackground) {
  // A 5 x 5 wall of 1-px leaves at 1 m with its centre leaf missing.
  std::vector<Eigen::Vector3f> pos, rgb;
  for (int j = 0; j < 5; ++j) {
    for (int i = 0; i < 5; ++i) {
      if (i == 2 && j == 2) continue;
      pos.emplace_back((i + 1.5f - 4.0f) / 8.0f, -((j + 1.5f) - 4.0f) / 8.0f, -1.0f);
      rgb.emplace_back(0.5f, 0.5f, 0.5f);
    }
  }
  const Model m = Diffuse(pos, rgb, 0.125);
  RenderOptions o;
  o.fill_pinholes = false;
  const RenderedView holes = RenderView(m, Camera(), o);
  o.fill_pinholes = true;
  const RenderedView filled = RenderView(m, Camera(), o);
  const size_t centre = 3 * 8 + 3;  // pixel (3, 3) is wall (2, 2)
  EXPECT_EQ(holes.image.rgba[4 * centre + 3], 0.0f);
  EXPECT_EQ(filled.image.rgba[4 * centre + 3], 1.0f);
  EXPECT_EQ(filled.image.rgba[4 * (7 * 8 + 7) + 3], 0.0f);  // the corner stays background
}

TEST(SurfelRenderer, OutputDoesNotDependOnThreadCount) {
  std::mt19937 rng(3);
  std::uniform_real_distribution<float> u(-1.0f, 1.0f);
  std::vector<Eigen::Vector3f> pos, rgb;
  for (int i = 0; i < 5000; ++i) {
    pos.emplace_back(0.5f * u(rng), 0.5f * u(rng), -1.5f + 0.01f * std::round(10 * u(rng)));
    rgb.emplace_back(std::abs(u(rng)), std::abs(u(rng)), std::abs(u(rng)));
  }
  const Model m = Diffuse(pos, rgb, 0.05);
  RenderOptions one, four;
  one.threads = 1;
  four.threads = 4;
  const RenderedView a = RenderView(m, Camera(), one), b = RenderView(m, Camera(), four);
  EXPECT_EQ(a.image.rgba, b.image.rgba);
  EXPECT_EQ(a.depth_m, b.depth_m);
}

// Every covered pixel shows a leaf whose rectangle its ray meets, and every pixel whose ray meets
// a rectangle is covered, checked in double precision against each leaf. The surfels are turned
// and tilted at random, and their rectangles run from a fifth of a pixel to about 6 px across, so
// both the 3 x 3 pixel window and the row spans of larger leaves are tested. A pixel whose ray
// passes within a part in 10^4 of a voxel of a rectangle's side may go either way.
TEST(SurfelRenderer, EveryPixelShowsALeafItsRayMeetsAndNoneIsMissed) {
  PinholeCamera cam;
  cam.width_px = cam.height_px = 32;
  cam.fl_x_px = cam.fl_y_px = 32.0;
  cam.cx_px = cam.cy_px = 16.0;
  const double voxel = 1.0 / 32;  // 1 px at 1 m
  std::mt19937 rng(11);
  std::uniform_real_distribution<float> u(-1.0f, 1.0f), size(0.1f, 3.0f);
  Model m;
  m.voxel_m = voxel;
  m.surfels = Surfels(voxel);
  for (int l = 0; l < 300; ++l) {
    m.position_m.emplace_back(0.6f * u(rng), 0.6f * u(rng), -1.0f - 0.3f * std::abs(u(rng)));
    m.background_rgb.emplace_back(0.5f, 0.5f, 0.5f);
    const Eigen::Vector3f normal = Eigen::Vector3f(0.6f * u(rng), 0.6f * u(rng), 1.0f).normalized();
    const float su = size(rng) * static_cast<float>(voxel),
                sv = size(rng) * static_cast<float>(voxel);
    m.surfels.Add({normal, static_cast<uint8_t>(l * 37), Eigen::Vector4f(-su, su, -0.7f * sv, sv)});
  }
  m.appearance = std::make_unique<DiffuseAppearance>();
  RenderOptions o;
  o.fill_pinholes = false;
  const RenderedView view = RenderView(m, cam, o);
  const double tol = 1e-4 * voxel;
  int covered = 0;
  for (int j = 0; j < 32; ++j) {
    for (int i = 0; i < 32; ++i) {
      const Eigen::Vector3d ray((i + 0.5 - 16.0) / 32.0, -(j + 0.5 - 16.0) / 32.0, -1.0);
      std::vector<bool> inside(m.leaf_count()), near_inside(m.leaf_count());
      bool any_inside = false;
      for (size_t l = 0; l < m.leaf_count(); ++l) {
        const Eigen::Vector3d c = m.position_m[l].cast<double>();
        const Eigen::Vector3d n = m.surfels.normal(l).cast<double>();
        const double t = n.dot(c) / n.dot(ray);
        if (!(t > 0)) continue;
        const Eigen::Vector3d d = t * ray - c;
        const double du = d.dot(m.surfels.basis(l).u.cast<double>());
        const double dv = d.dot(m.surfels.basis(l).v.cast<double>());
        const Eigen::Vector4d e = m.surfels.extent_m(l).cast<double>();
        near_inside[l] =
            du >= e(0) - tol && du <= e(1) + tol && dv >= e(2) - tol && dv <= e(3) + tol;
        inside[l] = du >= e(0) + tol && du <= e(1) - tol && dv >= e(2) + tol && dv <= e(3) - tol;
        any_inside = any_inside || inside[l];
      }
      const size_t p = static_cast<size_t>(j) * 32 + i;
      const uint32_t shown = view.leaf[p];
      if (any_inside) EXPECT_NE(shown, RenderedView::kNoLeaf) << i << " " << j;
      if (shown != RenderedView::kNoLeaf) {
        ++covered;
        EXPECT_TRUE(near_inside[shown]) << i << " " << j << " leaf " << shown;
      }
    }
  }
  EXPECT_GT(covered, 300);  // the test sees many covered pixels, not an empty image
}

}  // namespace
}  // namespace lumitree
