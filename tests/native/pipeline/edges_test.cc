// The model reproduces edges where the cameras saw them (native/README.md, "Geometry"): a small
// analytic scene, ray traced at pixel centres into a ring dataset, reconstructed with
// --method diffuse, and rendered from a held-out camera between the rings. The scene has each
// kind of edge: a texture edge and a shadow edge on a floor, the occlusion boundary of a plate
// hovering over the floor, and the floor's own silhouette against empty background.
#include <OpenImageIO/imageio.h>
#include <gtest/gtest.h>

#include <cmath>
#include <cstring>
#include <filesystem>
#include <functional>
#include <numbers>
#include <optional>

#include "fit/colour_term.h"
#include "fit/fit_model.h"
#include "fit/leaf_fitter.h"
#include "io/dataset.h"
#include "io/exr_view.h"
#include "io/fixtures.h"
#include "lightfield/bucketed_build.h"
#include "lightfield/leaf_order.h"
#include "lightfield/light_field.h"
#include "render/surfel_renderer.h"

namespace lumitree {
namespace {

constexpr int kPx = 64;
constexpr double kFocalPx = 80.0;

// What a pixel-centre ray hits: the region, the colour, the planar depth.
enum class Region { kBackground, kFloor, kPlate };
struct Hit {
  Region region = Region::kBackground;
  Eigen::Vector3f rgb = Eigen::Vector3f::Zero();
  double depth_m = 1e10;
  bool texture_b = false;  // floor: beyond the texture edge
  bool shadowed = false;   // floor: beyond the shadow edge
};

// Floor z = 0, |x|, |y| < 0.8; texture edge the line x + 0.3 y = 0.05, shadow edge the line
// y - 0.2 x = -0.3; a plate z = 0.3 over the rotated square |u|, |v| < 0.22 (u, v: x, y turned by
// 20 degrees, centred at (0.2, 0.25)). All edges slant across the pixel grid, so the rendered
// edge's position is measured to a fraction of a pixel.
Hit Trace(const Eigen::Vector3d& eye, const Eigen::Vector3d& ray, const Eigen::Vector3d& forward) {
  Hit h;
  auto planar = [&](double t) { return t * ray.dot(forward); };
  const double t_plate = (0.3 - eye.z()) / ray.z();
  if (t_plate > 0) {
    const Eigen::Vector3d p = eye + t_plate * ray;
    const double c = std::cos(0.349), s = std::sin(0.349);
    const double u = c * (p.x() - 0.2) + s * (p.y() - 0.25),
                 v = -s * (p.x() - 0.2) + c * (p.y() - 0.25);
    if (std::abs(u) < 0.22 && std::abs(v) < 0.22) {
      h.region = Region::kPlate;
      h.rgb = Eigen::Vector3f(0.1f, 0.5f, 0.2f);
      h.depth_m = planar(t_plate);
      return h;
    }
  }
  const double t_floor = -eye.z() / ray.z();
  if (t_floor > 0) {
    const Eigen::Vector3d p = eye + t_floor * ray;
    if (std::abs(p.x()) < 0.8 && std::abs(p.y()) < 0.8) {
      h.region = Region::kFloor;
      h.texture_b = p.x() + 0.3 * p.y() > 0.05;
      h.shadowed = p.y() - 0.2 * p.x() > -0.3;
      h.rgb = h.texture_b ? Eigen::Vector3f(0.2f, 0.3f, 0.7f) : Eigen::Vector3f(0.7f, 0.6f, 0.3f);
      if (h.shadowed) h.rgb *= 0.25f;
      h.depth_m = planar(t_floor);
    }
  }
  return h;
}

PinholeCamera RingCamera(double azimuth, double elevation) {
  PinholeCamera c;
  c.width_px = c.height_px = kPx;
  c.fl_x_px = c.fl_y_px = kFocalPx;
  c.cx_px = c.cy_px = kPx / 2.0;
  const Eigen::Vector3d target(0.0, 0.0, 0.1);
  const Eigen::Vector3d eye =
      target + 2.6 * Eigen::Vector3d(std::cos(elevation) * std::cos(azimuth),
                                     std::cos(elevation) * std::sin(azimuth), std::sin(elevation));
  const Eigen::Vector3d back = (eye - target).normalized();  // camera +Z
  const Eigen::Vector3d right = Eigen::Vector3d::UnitZ().cross(back).normalized();
  Eigen::Matrix3d r;
  r << right, back.cross(right), back;
  c.world_from_cam.linear() = r;
  c.world_from_cam.translation() = eye;
  return c;
}

std::vector<Hit> TraceView(const PinholeCamera& c) {
  std::vector<Hit> hits(kPx * kPx);
  const Eigen::Vector3d eye = c.CentreInWorld();
  const Eigen::Vector3d forward = -c.world_from_cam.linear().col(2);
  for (int j = 0; j < kPx; ++j) {
    for (int i = 0; i < kPx; ++i) {
      const Eigen::Vector3d ray = (c.UnprojectPixel(i, j, 1.0) - eye).normalized();
      hits[j * kPx + i] = Trace(eye, ray, forward);
    }
  }
  return hits;
}

void WriteView(const std::filesystem::path& path, const std::vector<Hit>& hits) {
  OIIO::ImageSpec spec(kPx, kPx, 5, OIIO::TypeDesc::FLOAT);
  spec.channelnames = testing::kViewChannels;
  std::vector<float> px;
  for (const Hit& h : hits) {
    const float a = h.region == Region::kBackground ? 0.0f : 1.0f;
    px.insert(px.end(), {h.rgb.x(), h.rgb.y(), h.rgb.z(), a, static_cast<float>(h.depth_m)});
  }
  auto out = OIIO::ImageOutput::create(path.string());
  ASSERT_TRUE(out && out->open(path.string(), spec));
  out->write_image(OIIO::TypeDesc::FLOAT, px.data());
  out->close();
}

// 3 rings x 12 cameras between 25 and 65 degrees of elevation; the held-out camera sits between
// two rings and two cameras.
struct Scene {
  Dataset dataset;
  PinholeCamera test_camera = RingCamera(0.4, 0.7);
};

const Scene& EdgeScene() {
  static const Scene* scene = [] {
    const auto dir = testing::FreshDir("edges");
    nlohmann::json doc = testing::Transforms(kPx, kPx, 0);
    doc["fl_x"] = doc["fl_y"] = kFocalPx;
    int index = 0;
    for (int ring = 0; ring < 3; ++ring) {
      for (int k = 0; k < 12; ++k, ++index) {
        const PinholeCamera c = RingCamera(2 * std::numbers::pi * (k + 0.5 * ring) / 12,
                                           (25.0 + 20.0 * ring) * std::numbers::pi / 180);
        const std::string file = "train/" + std::to_string(index) + ".exr";
        WriteView(dir / file, TraceView(c));
        const Eigen::Matrix4d m = c.world_from_cam.matrix();
        nlohmann::json rows;
        for (int r = 0; r < 4; ++r) rows.push_back({m(r, 0), m(r, 1), m(r, 2), m(r, 3)});
        doc["frames"].push_back(
            {{"file_path", file}, {"split", "train"}, {"transform_matrix", rows}});
      }
    }
    testing::WriteJson(dir / "transforms.json", doc);
    auto ds = LoadDataset(dir);
    EXPECT_TRUE(ds.ok()) << ds.message();
    return new Scene{std::move(ds.value())};
  }();
  return *scene;
}

Model Reconstruct(const Dataset& ds, int threads) {
  LightFieldOptions lo;
  lo.threads = threads;
  lo.progress = false;
  auto lf = BuildLightField(ds, lo);
  EXPECT_TRUE(lf.ok()) << lf.message();
  FitOptions fo;
  fo.method = Method::kDiffuse;
  fo.threads = threads;
  fo.progress = false;
  auto model = FitModel(lf.value(), fo, MakeDiffuseFitter);
  EXPECT_TRUE(model.ok()) << model.message();
  ColourTermOptions co;
  co.threads = threads;
  EXPECT_TRUE(FitColourTerms(lf.value(), co, &model.value()).ok());
  return std::move(model.value());
}

// How far the rendered edge lies from the true one, in pixels: the pixels classified to the
// wrong side, over the edge's length. `side(p)` classifies the render's pixel p (nothing: not a
// pixel of either side); `truth_side(p)` the truth's; `in_band(p)` keeps the pixels near this edge
// and away from the others. The length is the hypotenuse of the edge's horizontal and vertical
// crossings of pixel pairs.
double EdgeOffsetPx(const std::function<std::optional<bool>(int)>& side,
                    const std::function<std::optional<bool>(int)>& truth_side,
                    const std::function<bool(int)>& in_band) {
  int wrong = 0, cross_h = 0, cross_v = 0;
  for (int j = 0; j < kPx; ++j) {
    for (int i = 0; i < kPx; ++i) {
      const int p = j * kPx + i;
      if (!in_band(p)) continue;
      const auto t = truth_side(p);
      if (!t) continue;
      const auto r = side(p);
      wrong += !r || *r != *t;
      if (i + 1 < kPx && in_band(p + 1) && truth_side(p + 1) && *truth_side(p + 1) != *t) ++cross_h;
      if (j + 1 < kPx && in_band(p + kPx) && truth_side(p + kPx) && *truth_side(p + kPx) != *t)
        ++cross_v;
    }
  }
  const double length = std::hypot(cross_h, cross_v);
  EXPECT_GT(length, 10.0) << "the edge must cross the view";
  return wrong / length;
}

// Pixels whose 5 x 5 neighbourhood in the truth satisfies `pred` everywhere.
std::function<bool(int)> Around(const std::vector<Hit>& truth,
                                std::function<bool(const Hit&)> pred) {
  return [&truth, pred](int p) {
    const int i = p % kPx, j = p / kPx;
    for (int dj = -2; dj <= 2; ++dj) {
      for (int di = -2; di <= 2; ++di) {
        const int x = std::clamp(i + di, 0, kPx - 1), y = std::clamp(j + dj, 0, kPx - 1);
        if (!pred(truth[y * kPx + x])) return false;
      }
    }
    return true;
  };
}

class EdgesTest : public ::testing::Test {
 protected:
  void SetUp() override {
    model_ = std::make_unique<Model>(Reconstruct(EdgeScene().dataset, 2));
    view_ = RenderView(*model_, EdgeScene().test_camera, {});
    truth_ = TraceView(EdgeScene().test_camera);
  }
  Eigen::Vector3f Rendered(int p) const {
    return Eigen::Map<const Eigen::Vector3f>(&view_.image.rgba[4 * p]);
  }
  bool Covered(int p) const { return view_.image.rgba[4 * p + 3] > 0.5f; }
  // The floor colour of the given sides nearest to the rendered pixel.
  std::optional<bool> NearestFloorSide(int p, bool texture_axis) const {
    if (!Covered(p)) return std::nullopt;
    float best = 1e9f;
    bool side = false;
    for (bool b : {false, true}) {
      for (bool s : {false, true}) {
        Eigen::Vector3f c =
            b ? Eigen::Vector3f(0.2f, 0.3f, 0.7f) : Eigen::Vector3f(0.7f, 0.6f, 0.3f);
        if (s) c *= 0.25f;
        const float d = (Rendered(p) - c).squaredNorm();
        if (d < best) {
          best = d;
          side = texture_axis ? b : s;
        }
      }
    }
    return side;
  }

  std::unique_ptr<Model> model_;
  RenderedView view_;
  std::vector<Hit> truth_;
};

// Measured on this scene (64 px, 36 train views, the held-out camera): texture 0.000 px, shadow
// 0.202 px, occlusion 0.247 px, silhouette 0.096 px (texture 0.059 px and shadow 0.283 px when
// the colour term had no offset and started from no term). Each bound is its measurement plus
// about 20%, the texture's a few hundredths of a pixel, the shadow's the goal for every kind,
// 0.25 px.
constexpr double kMaxTextureOffsetPx = 0.03;
constexpr double kMaxShadowOffsetPx = 0.25;
constexpr double kMaxOcclusionOffsetPx = 0.30;
constexpr double kMaxSilhouetteOffsetPx = 0.12;

TEST_F(EdgesTest, TextureAndShadowEdgesLieWhereTheCamerasSawThem) {
  const auto floor_only = Around(truth_, [](const Hit& h) { return h.region == Region::kFloor; });
  const double texture = EdgeOffsetPx(
      [&](int p) { return NearestFloorSide(p, true); },
      [&](int p) { return std::optional<bool>(truth_[p].texture_b); },
      [&](int p) {
        return floor_only(p) &&
               Around(truth_, [&](const Hit& h) { return h.shadowed == truth_[p].shadowed; })(p);
      });
  const double shadow = EdgeOffsetPx([&](int p) { return NearestFloorSide(p, false); },
                                     [&](int p) { return std::optional<bool>(truth_[p].shadowed); },
                                     [&](int p) {
                                       return floor_only(p) && Around(truth_, [&](const Hit& h) {
                                                return h.texture_b == truth_[p].texture_b;
                                              })(p);
                                     });
  std::printf("edge offset: texture %.3f px, shadow %.3f px\n", texture, shadow);
  EXPECT_LE(texture, kMaxTextureOffsetPx);
  EXPECT_LE(shadow, kMaxShadowOffsetPx);
}

TEST_F(EdgesTest, OcclusionBoundaryAndSilhouetteLieWhereTheCamerasSawThem) {
  const std::vector<float>& depth = view_.depth_m;
  // Plate or floor, by the rendered depth against the truth's two depths at that pixel: the
  // plate lies 0.3 m above the floor, several voxels nearer.
  const double occlusion = EdgeOffsetPx(
      [&](int p) -> std::optional<bool> {
        if (!Covered(p)) return std::nullopt;
        const Eigen::Vector3f plate(0.1f, 0.5f, 0.2f);
        return (Rendered(p) - plate).norm() < 0.1f && depth[p] < 10.0f;
      },
      [&](int p) { return std::optional<bool>(truth_[p].region == Region::kPlate); },
      Around(truth_, [](const Hit& h) { return h.region != Region::kBackground; }));
  const double silhouette = EdgeOffsetPx(
      [&](int p) { return std::optional<bool>(Covered(p)); },
      [&](int p) { return std::optional<bool>(truth_[p].region != Region::kBackground); },
      Around(truth_, [](const Hit& h) { return h.region != Region::kPlate; }));
  std::printf("edge offset: occlusion %.3f px, silhouette %.3f px\n", occlusion, silhouette);
  EXPECT_LE(occlusion, kMaxOcclusionOffsetPx);
  EXPECT_LE(silhouette, kMaxSilhouetteOffsetPx);
}

// Inside each surface (every truth pixel within two pixels is that surface) nothing is missing,
// including the floor at the far side, which the held-out camera sees at a grazing angle.
TEST_F(EdgesTest, NoHolesInsideSurfaces) {
  const auto inside = Around(truth_, [](const Hit& h) { return h.region != Region::kBackground; });
  int inner = 0, holes = 0;
  for (int p = 0; p < kPx * kPx; ++p) {
    if (!inside(p)) continue;
    ++inner;
    holes += !Covered(p);
  }
  EXPECT_GT(inner, kPx * kPx / 4);
  EXPECT_EQ(holes, 0);
}

// The build keeps no points: it recomputes them from each sample's distance and direction
// (native/README.md, "Samples"), and finds the median footprint by counting. Checked against the
// views themselves: one sample per surface pixel, leaves in key order with their samples in view
// order, each leaf's mean point inside its cell, and the voxel the median footprint.
TEST(LightFieldBuild, EverySurfacePixelOnceInLeafOrderAndTheMedianFootprint) {
  const Dataset& ds = EdgeScene().dataset;
  std::vector<float> footprints_m;
  for (const DatasetFrame* f : ds.Split("train")) {
    auto view = ReadViewExr(ds.PathOf(*f), ViewReadOptions{}, kPx, kPx);
    ASSERT_TRUE(view.ok()) << view.message();
    for (size_t p = 0; p < view->pixels(); ++p) {
      if (IsSurfacePixel(view->alpha[p], view->depth_m[p], ds))
        footprints_m.push_back(static_cast<float>(view->depth_m[p] / kFocalPx));
    }
  }
  LightFieldOptions lo;
  lo.progress = false;
  auto lf = BuildLightField(ds, lo);
  ASSERT_TRUE(lf.ok()) << lf.message();
  ASSERT_EQ(lf->samples.size(), footprints_m.size());
  std::nth_element(footprints_m.begin(), footprints_m.begin() + footprints_m.size() / 2,
                   footprints_m.end());
  // Recomputed from distance and direction, the footprint differs from depth / focal length by
  // rounding only (measured: 1.2e-7 relative, one float ulp).
  EXPECT_NEAR(lf->voxel_m, footprints_m[footprints_m.size() / 2], 1e-6 * lf->voxel_m);
  const auto& keys = lf->octree.keys();
  for (size_t leaf = 0; leaf < lf->leaf_count(); ++leaf) {
    if (leaf > 0) {
      ASSERT_LT(keys[leaf - 1], keys[leaf]);
    }
    const auto samples = lf->SamplesOf(leaf);
    ASSERT_FALSE(samples.empty()) << leaf;
    for (size_t i = 1; i < samples.size(); ++i) ASSERT_LE(samples[i - 1].view(), samples[i].view());
    const Eigen::AlignedBox3d cell = lf->octree.grid().CellBox(keys[leaf]);
    if (cell.exteriorDistance(lf->leaf_position_m[leaf].cast<double>()) > 1e-6) {
      std::fprintf(stderr, "leaf %zu n=%zu pos %g %g %g cell %g %g %g - %g %g %g\n", leaf,
                   samples.size(), lf->leaf_position_m[leaf].x(), lf->leaf_position_m[leaf].y(),
                   lf->leaf_position_m[leaf].z(), cell.min().x(), cell.min().y(), cell.min().z(),
                   cell.max().x(), cell.max().y(), cell.max().z());
      for (const auto& x : samples)
        std::fprintf(stderr, "  view %u dist %g uv %g %g\n", x.view(), x.distance_m(), x.uv_m().x(),
                     x.uv_m().y());
    }
    ASSERT_LT(cell.exteriorDistance(lf->leaf_position_m[leaf].cast<double>()), 1e-6) << leaf;
  }
}

// The bounded-memory build (native/README.md, "Bounded memory") equals the in-memory one: the same
// leaves, tables and samples, bucket by bucket. Limits of 5000 samples (about 20 buckets here)
// and of 1 (every coarse cell its own bucket, each over the limit) force many buckets.
TEST(LightFieldBuild, BucketsEqualTheInMemoryBuild) {
  const Dataset& ds = EdgeScene().dataset;
  LightFieldOptions lo;
  lo.progress = false;
  auto whole = BuildLightField(ds, lo);
  ASSERT_TRUE(whole.ok()) << whole.message();
  for (uint64_t limit : {uint64_t{5000}, uint64_t{1}}) {
    BucketOptions bo;
    bo.max_bucket_samples = limit;
    bo.scratch_folder = testing::FreshDir("buckets") / "scratch";
    std::filesystem::create_directories(bo.scratch_folder);
    auto lf = BuildLightFieldInBuckets(ds, lo, bo);
    ASSERT_TRUE(lf.ok()) << lf.message();
    ASSERT_GT(lf->buckets->count(), 10u) << limit;
    EXPECT_TRUE(std::filesystem::is_empty(bo.scratch_folder)) << "scratch files are unlinked";
    EXPECT_EQ(lf->sample_count(), whole->samples.size());
    EXPECT_EQ(lf->voxel_m, whole->voxel_m);
    EXPECT_EQ(lf->octree.keys(), whole->octree.keys());
    EXPECT_EQ(lf->leaf_offset, whole->leaf_offset);
    EXPECT_EQ(lf->leaf_position_m, whole->leaf_position_m);
    EXPECT_EQ(lf->neighbourhood_normals.normal, whole->neighbourhood_normals.normal);
    for (size_t i = 0; i < lf->leaf_count(); ++i) {
      ASSERT_EQ(lf->leaf_surface[i].extent_m, whole->leaf_surface[i].extent_m) << i;
      ASSERT_EQ(lf->leaf_surface[i].normal, whole->leaf_surface[i].normal) << i;
    }
    size_t leaves_seen = 0;
    const Status s = lf->ForEachLeafRange([&](size_t begin, size_t end) {
      ASSERT_EQ(begin, leaves_seen);
      leaves_seen = end;
      for (size_t leaf = begin; leaf < end; ++leaf) {
        const auto a = lf->SamplesOf(leaf), b = whole->SamplesOf(leaf);
        ASSERT_EQ(a.size(), b.size());
        ASSERT_EQ(std::memcmp(a.data(), b.data(), a.size_bytes()), 0) << leaf;
      }
    });
    EXPECT_TRUE(s.ok()) << s.message();
    EXPECT_EQ(leaves_seen, lf->leaf_count());
    // Every third leaf held at once, as a scene fit holds its glossy leaves; a limit one sample
    // short of them is refused.
    std::vector<bool> wanted(lf->leaf_count());
    uint64_t held = 0;
    for (size_t i = 0; i < wanted.size(); i += 3) {
      wanted[i] = true;
      held += whole->SamplesOf(i).size();
    }
    EXPECT_FALSE(lf->HoldResident(wanted, held - 1).ok());
    ASSERT_TRUE(lf->HoldResident(wanted, held).ok());
    EXPECT_EQ(lf->samples.size(), held);
    for (size_t leaf = 0; leaf < lf->leaf_count(); ++leaf) {
      const auto a = lf->SamplesOf(leaf), b = whole->SamplesOf(leaf);
      if (!wanted[leaf]) {
        ASSERT_TRUE(a.empty()) << leaf;
        continue;
      }
      ASSERT_EQ(a.size(), b.size());
      ASSERT_EQ(std::memcmp(a.data(), b.data(), a.size_bytes()), 0) << leaf;
    }
  }
}

// A voxel of 20 um makes 17 octree levels: 51 key bits and the index's 17 do not share a word,
// so both builds sort 12-byte records. Leaves stay in key order with each mean in its cell, and
// the builds agree.
TEST(LightFieldBuild, WideRecordsWhereKeyAndIndexDoNotShareAWord) {
  const Dataset& ds = EdgeScene().dataset;
  LightFieldOptions lo;
  lo.progress = false;
  lo.voxel_m = 2e-5;
  auto lf = BuildLightField(ds, lo);
  ASSERT_TRUE(lf.ok()) << lf.message();
  ASSERT_FALSE(PackedRecordsFit(3 * lf->octree.grid().levels(), lf->samples.size()));
  const auto& keys = lf->octree.keys();
  for (size_t leaf = 0; leaf < lf->leaf_count(); ++leaf) {
    if (leaf > 0) {
      ASSERT_LT(keys[leaf - 1], keys[leaf]);
    }
    const Eigen::AlignedBox3d cell = lf->octree.grid().CellBox(keys[leaf]);
    ASSERT_LT(cell.exteriorDistance(lf->leaf_position_m[leaf].cast<double>()), 1e-6) << leaf;
  }
  BucketOptions bo;
  bo.max_bucket_samples = 5000;
  bo.scratch_folder = testing::FreshDir("wide_buckets");
  auto bucketed = BuildLightFieldInBuckets(ds, lo, bo);
  ASSERT_TRUE(bucketed.ok()) << bucketed.message();
  EXPECT_EQ(bucketed->octree.keys(), keys);
  EXPECT_EQ(bucketed->leaf_offset, lf->leaf_offset);
  EXPECT_EQ(bucketed->leaf_position_m, lf->leaf_position_m);
}

TEST_F(EdgesTest, ModelAndRenderDoNotDependOnThreadCount) {
  const Model one = Reconstruct(EdgeScene().dataset, 1);
  RenderOptions serial;
  serial.threads = 1;
  const RenderedView a = RenderView(one, EdgeScene().test_camera, serial);
  EXPECT_EQ(a.image.rgba, view_.image.rgba);
  EXPECT_EQ(a.depth_m, view_.depth_m);
  ASSERT_EQ(one.leaf_count(), model_->leaf_count());
  for (size_t i = 0; i < one.leaf_count(); ++i) {
    ASSERT_EQ(one.surfels.extent_m(i), model_->surfels.extent_m(i)) << i;
    ASSERT_EQ(one.surfels.ColourDetail(i, Eigen::Vector2f(1e-3f, 2e-3f)),
              model_->surfels.ColourDetail(i, Eigen::Vector2f(1e-3f, 2e-3f)))
        << i;
  }
}

}  // namespace
}  // namespace lumitree
