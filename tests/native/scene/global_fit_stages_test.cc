// Each stage of FitGlobalModel on its own, in order, on the synthetic glossy floor: one point
// light, one Phong material, no occluder (tests/native/lightfield/synthetic_light_field.h). Each
// stage's output is checked against the floor's truth before the next stage uses it.
#include "scene/global_fit_stages.h"

#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>

#include "lightfield/synthetic_light_field.h"
#include "scene/light_worth.h"

namespace lumitree {
namespace {

class GlobalFitStages : public ::testing::Test {
 protected:
  void SetUp() override {
    lf_ = floor_.Build();
    options_.method = Method::kGlobal;
    options_.progress = false;
    options_.threads = 1;
    g_.material_fit.shape = LobeShape::kPhong;  // the floor's own lobe
    s_.method = Method::kGlobal;
    s_.normals = EstimateNormals(lf_, options_, g_);
  }
  // The stages up to and including the material fit.
  void ThroughMaterialFit() {
    ASSERT_TRUE(FitPerPoint(lf_, options_, nullptr, &s_).ok());
    FindLights(g_, &s_, &report_);
    ASSERT_EQ(s_.lights.size(), 1u);
    GroupMaterials(lf_, g_, &s_);
    TraceShadows(lf_, options_, g_, &s_);
    s_.materials.assign(s_.members.size(), SceneMaterial{});
    FitMaterials(lf_, options_, g_, &s_, [](size_t) { return true; });
  }
  double DegreesBetween(const Eigen::Vector3f& a, const Eigen::Vector3d& b) const {
    return std::acos(std::clamp(a.cast<double>().normalized().dot(b.normalized()), -1.0, 1.0)) *
           180.0 / M_PI;
  }

  testing::GlossyFloor floor_;
  LightField lf_;
  FitOptions options_;
  GlobalFitOptions g_;
  GlobalFitState s_;
  GlobalFitReport report_;
};

TEST_F(GlobalFitStages, NormalsAreTheFloors) {
  ASSERT_EQ(s_.normals.normal.size(), lf_.leaf_count());
  for (const auto& n : s_.normals.normal) EXPECT_TRUE(n.isApprox(Eigen::Vector3f::UnitZ()));
}

// Every leaf's highlight is a lobe about its light's mirror direction.
TEST_F(GlobalFitStages, PerPointLobesPointAtTheMirrorDirections) {
  ASSERT_TRUE(FitPerPoint(lf_, options_, nullptr, &s_).ok());
  ASSERT_EQ(s_.lobes.size(), lf_.leaf_count());
  double worst_deg = 0.0;
  for (size_t i = 0; i < lf_.leaf_count(); ++i) {
    ASSERT_EQ(s_.lobes[i].size(), 1u) << i;
    const Eigen::Vector3d l = (floor_.light_m - lf_.leaf_position_m[i].cast<double>()).normalized();
    worst_deg =
        std::max(worst_deg, DegreesBetween(s_.lobes[i][0].centre_dir, {-l.x(), -l.y(), l.z()}));
  }
  std::printf("per-point lobes: worst %.3f deg off the mirror direction\n", worst_deg);
  EXPECT_LT(worst_deg, 1.0);  // measured 0.07
}

TEST_F(GlobalFitStages, OneLightIsFoundWhereItIs) {
  ASSERT_TRUE(FitPerPoint(lf_, options_, nullptr, &s_).ok());
  FindLights(g_, &s_, &report_);
  ASSERT_EQ(s_.lights.size(), 1u);
  EXPECT_EQ(report_.rays, lf_.leaf_count());
  ASSERT_EQ(s_.lights[0].type, LightType::kPoint);
  const double error_m = (s_.lights[0].position_m.cast<double>() - floor_.light_m).norm();
  std::printf("light: %.4f m from the truth, %.2f m away\n", error_m, floor_.light_m.norm());
  EXPECT_LT(error_m, 0.05 * floor_.light_m.norm());  // measured 3.0%: 3.9 cm at 1.3 m
}

TEST_F(GlobalFitStages, OneMaterialSeesTheLightEverywhere) {
  ASSERT_TRUE(FitPerPoint(lf_, options_, nullptr, &s_).ok());
  FindLights(g_, &s_, &report_);
  GroupMaterials(lf_, g_, &s_);
  ASSERT_EQ(s_.members.size(), 1u);
  EXPECT_EQ(s_.members[0].size(), lf_.leaf_count());
  EXPECT_TRUE(s_.candidate[0]);
  EXPECT_TRUE(s_.clusters.mean_rgb[0].isApprox(floor_.diffuse_rgb.cast<float>(), 0.02f))
      << s_.clusters.mean_rgb[0].transpose();
  TraceShadows(lf_, options_, g_, &s_);
  ASSERT_EQ(s_.visible.size(), lf_.leaf_count());
  for (uint8_t v : s_.visible) EXPECT_EQ(v, 1u);  // nothing stands between floor and light
}

// Leaves whose backgrounds took a highlight (or a silhouette's mix) are too bright and too white
// to join the floor by colour; they join it anyway, with their neighbours' median background.
// A leaf darker than the floor about it is another surface as far as colour tells, and stays
// out.
TEST_F(GlobalFitStages, BrightLeavesInNoMaterialJoinTheMaterialAboutThem) {
  ASSERT_TRUE(FitPerPoint(lf_, options_, nullptr, &s_).ok());
  FindLights(g_, &s_, &report_);
  const size_t n = lf_.leaf_count();
  const std::vector<size_t> bright = {n / 5, 2 * n / 5, 3 * n / 5};
  const size_t dark = 4 * n / 5;
  const Eigen::Vector3f floor_rgb = floor_.diffuse_rgb.cast<float>();
  for (size_t i : bright) s_.model.background_rgb[i] = 2.0f * floor_rgb + Eigen::Vector3f::Ones();
  s_.model.background_rgb[dark] = 0.3f * floor_rgb;
  GroupMaterials(lf_, g_, &s_);
  ASSERT_EQ(s_.members.size(), 1u);
  for (size_t i : bright) {
    EXPECT_EQ(s_.clusters.leaf_material[i], 0u) << i;
    EXPECT_TRUE(s_.wanted[i]);
    // The floor's backgrounds, each within the per-point fit's noise of its colour.
    EXPECT_TRUE(s_.model.background_rgb[i].isApprox(floor_rgb, 0.02f))
        << s_.model.background_rgb[i].transpose();
  }
  EXPECT_EQ(s_.clusters.leaf_material[dark], kNoMaterialIndex);
  EXPECT_EQ(s_.members[0].size(), n - 1);
  EXPECT_TRUE(std::is_sorted(s_.members[0].begin(), s_.members[0].end()));
}

TEST_F(GlobalFitStages, TheMaterialFitRecoversTheExponentAndColour) {
  ThroughMaterialFit();
  ASSERT_EQ(s_.materials.size(), 1u);
  const SceneMaterial& m = s_.materials[0];
  std::printf("material: n = %.2f (truth %.0f), ks = %.3f %.3f %.3f (truth %.1f)\n", m.exponent,
              floor_.exponent, m.specular_rgb.x(), m.specular_rgb.y(), m.specular_rgb.z(),
              floor_.specular_rgb.x());
  ASSERT_TRUE(m.specular());
  EXPECT_NEAR(std::log(m.exponent), std::log(floor_.exponent), 0.05);
  EXPECT_TRUE(m.specular_rgb.isApprox(floor_.specular_rgb.cast<float>(), 0.05f));
}

// The shape choice's squares against the fit's Huber cost: equal where every residual is
// within Huber's threshold (the floor's exact samples under its own fitted lobe), larger where
// the lobe is off by more (half the specular colour; measured: Huber 1.05, squares 2.79, so
// 1.2x leaves a wide margin).
TEST_F(GlobalFitStages, TheShapeChoiceCountsLargeResidualsInFull) {
  ThroughMaterialFit();
  ASSERT_EQ(s_.materials.size(), 1u);
  const MaterialFitInput in = s_.MaterialInput();
  const double clip = g_.material_fit.clip_level;
  SceneMaterial m = s_.materials[0];
  const double huber = MaterialHeldOutCost(lf_, in, s_.members[0], m, clip);
  const double squares = MaterialHeldOutSquares(lf_, in, s_.members[0], m, clip);
  EXPECT_GT(huber, 0.0);
  EXPECT_NEAR(squares, huber, 1e-9 * huber);
  m.specular_rgb *= 0.5f;
  const double huber_off = MaterialHeldOutCost(lf_, in, s_.members[0], m, clip);
  const double squares_off = MaterialHeldOutSquares(lf_, in, s_.members[0], m, clip);
  EXPECT_GT(huber_off, huber);
  std::printf("held-out: huber %.4g, squares %.4g; lobe halved: huber %.4g, squares %.4g\n", huber,
              squares, huber_off, squares_off);
  EXPECT_GT(squares_off, 1.2 * huber_off);
}

// The floor's left and right halves in two diffuse colours (a texture), under one lobe or,
// with `right_exponent`, under a sharper one on the right: two materials by colour.
class TexturedFloorStages : public GlobalFitStages {
 protected:
  void Texture(double right_exponent) {
    floor_.leaves_per_side = 12;
    floor_.noise_sd = 0.02;  // a renderer's few samples a pixel
    const Eigen::Vector3d right_rgb(0.1, 0.2, 0.35);
    floor_.added_rgb = [this, right_rgb, right_exponent](const Eigen::Vector3d& p,
                                                         const Eigen::Vector3d& d) {
      if (p.x() < 0.0) return Eigen::Vector3d::Zero().eval();
      const Eigen::Vector3d l = (floor_.light_m - p).normalized();
      const double c = std::max(0.0, Eigen::Vector3d(-l.x(), -l.y(), l.z()).dot(d));
      return (right_rgb - floor_.diffuse_rgb +
              floor_.specular_rgb * (std::pow(c, right_exponent) - std::pow(c, floor_.exponent)))
          .eval();
    };
    GlobalFitStages::SetUp();
  }
  void SetUp() override {}  // each test textures the floor first
};

TEST_F(TexturedFloorStages, OneLobeOverTwoColoursIsOneMaterial) {
  Texture(floor_.exponent);
  ThroughMaterialFit();
  ASSERT_EQ(s_.materials.size(), 2u);  // by diffuse colour
  ASSERT_TRUE(s_.materials[0].specular() && s_.materials[1].specular());
  JoinMaterialsByLobes(lf_, options_, g_, &s_, &report_);
  ASSERT_EQ(report_.joins.size(), 1u);
  std::printf("held-out cost: parts %.5f, joined %.5f; joined n = %.2f\n",
              report_.joins[0].held_out_parts, report_.joins[0].held_out_joined,
              s_.materials[0].exponent);
  EXPECT_TRUE(report_.joins[0].kept);
  // One lobe with half the parameters for the same samples: the held-out cost rises by no more
  // than the join allows (measured: +0.27% with this noise; without noise, the cost is so
  // small that the joined lobe's 0.2% off in exponent costs 15% more, and no join is kept).
  EXPECT_LE(report_.joins[0].held_out_joined, 1.01 * report_.joins[0].held_out_parts);
  ASSERT_EQ(s_.materials.size(), 1u);
  ASSERT_EQ(s_.members[0].size(), lf_.leaf_count());
  for (size_t i = 0; i < lf_.leaf_count(); ++i) EXPECT_EQ(s_.clusters.leaf_material[i], 0u);
  EXPECT_EQ(s_.shape.size(), 1u);
  EXPECT_NEAR(std::log(s_.materials[0].exponent), std::log(floor_.exponent), 0.05);
  // Each leaf keeps its own diffuse colour: the joined material's is their mean.
  EXPECT_NE(s_.model.background_rgb[0], s_.model.background_rgb[lf_.leaf_count() - 1]);
}

TEST_F(TexturedFloorStages, LobesThatDisagreeStayTwoMaterials) {
  Texture(10.0 * floor_.exponent);
  ThroughMaterialFit();
  ASSERT_EQ(s_.materials.size(), 2u);
  JoinMaterialsByLobes(lf_, options_, g_, &s_, &report_);
  EXPECT_TRUE(report_.joins.empty());
  EXPECT_EQ(s_.materials.size(), 2u);
}

// Refinement runs when the material is sharp enough. The rays' light sits 3.9 cm off (measured);
// fitted to the samples themselves, which are exact, the light moves onto the truth.
TEST_F(GlobalFitStages, RefinementKeepsAnExactLightAndDropKeepsASeenOne) {
  ThroughMaterialFit();
  const double before_m = (s_.lights[0].position_m.cast<double>() - floor_.light_m).norm();
  g_.light_refine.min_exponent = 1.0;  // refine whatever the material's exponent
  RefineLights(lf_, options_, g_, &s_, &report_);
  ASSERT_EQ(report_.refinements.size(), 1u);
  EXPECT_LE(report_.refinements[0].cost_after, report_.refinements[0].cost_before);
  // Exact samples: the held-out views agree, and keep it.
  EXPECT_LT(report_.refinements[0].held_out_after, report_.refinements[0].held_out_before);
  EXPECT_TRUE(report_.refinements[0].kept);
  const double after_m = (s_.lights[0].position_m.cast<double>() - floor_.light_m).norm();
  std::printf("refined light: %.4f m from the truth (was %.4f), radius %.4f m\n", after_m, before_m,
              s_.lights[0].radius_m);
  EXPECT_LT(after_m, 0.5 * before_m);  // measured 0.1 mm
  DropUnseenLights(&s_, &report_);
  EXPECT_EQ(s_.lights.size(), 1u);
  EXPECT_EQ(report_.lights_dropped, 0u);
}

// Views that disagree: the held-out ones see the light at other_light_m, 15 cm from where the
// train views see it. Started there, the refinement moves the light towards the train views'
// light (to 1 mm, measured), which predicts the held-out views worse (cost 0.21 -> 0.62), so it
// is not kept and the light stays.
TEST_F(GlobalFitStages, ARefinementTheHeldOutViewsContradictIsNotKept) {
  floor_.other_light_in_view = [](uint32_t view) { return IsHeldOutView(view); };
  lf_ = floor_.Build();
  s_.normals = EstimateNormals(lf_, options_, g_);
  // The rays see both lights; the test starts from the held-out views' one alone.
  ASSERT_TRUE(FitPerPoint(lf_, options_, nullptr, &s_).ok());
  FindLights(g_, &s_, &report_);
  s_.lights.assign(1, SceneLight{});
  s_.lights[0].position_m = floor_.other_light_m.cast<float>();
  GroupMaterials(lf_, g_, &s_);
  TraceShadows(lf_, options_, g_, &s_);
  s_.materials.assign(s_.members.size(), SceneMaterial{});
  FitMaterials(lf_, options_, g_, &s_, [](size_t) { return true; });
  RefineLights(lf_, options_, g_, &s_, &report_);
  ASSERT_EQ(report_.refinements.size(), 1u);
  const GlobalFitReport::Refinement& r = report_.refinements[0];
  std::printf("held-out cost %.4f -> %.4f; refined light %.3f m from the train views' light\n",
              r.held_out_before, r.held_out_after,
              (r.result.position_m.cast<double>() - floor_.light_m).norm());
  EXPECT_LT(r.cost_after, r.cost_before);
  EXPECT_GT(r.held_out_after, r.held_out_before);
  EXPECT_FALSE(r.kept);
  EXPECT_EQ(s_.lights[0].position_m, floor_.other_light_m.cast<float>());
}

// A second light that lights nothing in the samples: on the held-out views its lobes predict
// highlights that are not there, so it is dropped, and the true light stays.
TEST_F(GlobalFitStages, ALightMustEarnItsPlaceOnTheHeldOutViews) {
  ThroughMaterialFit();
  SceneLight stray;
  stray.position_m = Eigen::Vector3f(-1.0f, 1.0f, 1.5f);
  s_.lights.push_back(stray);
  for (uint8_t& v : s_.visible) v |= 2u;
  DropUnearnedLights(lf_, options_, g_, &s_, &report_);
  ASSERT_EQ(report_.held_out.size(), 2u);
  std::printf("held-out gain: true light %.3f, stray light %.3f (%zu samples)\n",
              report_.held_out[0].gain, report_.held_out[1].gain, report_.held_out[1].samples);
  EXPECT_GT(report_.held_out[0].gain, 0.3);  // measured 0.90; the stray light -65
  EXPECT_LT(report_.held_out[1].gain, 0.0);
  EXPECT_EQ(report_.lights_unearned, 1u);
  ASSERT_EQ(s_.lights.size(), 1u);
  EXPECT_LT((s_.lights[0].position_m.cast<double>() - floor_.light_m).norm(), 0.1);
  for (uint8_t v : s_.visible) EXPECT_EQ(v, 1u);
  EXPECT_TRUE(s_.materials[0].specular());
}

TEST_F(GlobalFitStages, ALightNoSpecularMaterialSeesIsDropped) {
  ThroughMaterialFit();
  s_.materials[0].specular_rgb.setZero();  // as if the fit had found the floor diffuse
  DropUnseenLights(&s_, &report_);
  EXPECT_TRUE(s_.lights.empty());
  EXPECT_EQ(report_.lights_dropped, 1u);
  for (uint8_t v : s_.visible) EXPECT_EQ(v, 0u);
}

// The assembled model predicts the floor's samples from the light, the normal and the material.
TEST_F(GlobalFitStages, TheAssembledModelReproducesTheSamples) {
  ThroughMaterialFit();
  DropUnseenLights(&s_, &report_);
  const Model m = AssembleGlobalModel(&s_, &report_);
  EXPECT_EQ(report_.leaves_with_global_lobes, lf_.leaf_count());
  double sum = 0.0, peak = 0.0;
  for (size_t i = 0; i < lf_.leaf_count(); ++i) {
    for (const LightFieldSample& sample : lf_.SamplesOf(i)) {
      sum += (m.Radiance(i, sample.dir_to_camera().cast<double>()) - sample.rgb()).squaredNorm();
      peak = std::max(peak, static_cast<double>(sample.rgb().maxCoeff()));
    }
  }
  const double rms = std::sqrt(sum / (3.0 * lf_.samples.size()));
  std::printf("assembled model: sample RMS %.4f (peak %.2f)\n", rms, peak);
  EXPECT_LT(rms, 0.01);  // measured 0.0028, the registry test's global figure
}

// auto, on a floor whose samples carry noise (0.05 a channel): each leaf's own lobes follow
// its samples' noise, and the scene's one lobe, fitted to every leaf at once, predicts the
// held-out views better (Huber cost 1.56 against 1.58, measured; no lobe 3.80); the material
// keeps it, and its leaves' own lobes go.
TEST_F(GlobalFitStages, AutoKeepsTheSceneLobesWhereTheyPredictTheHeldOutViewsBest) {
  floor_.noise_sd = 0.05;
  lf_ = floor_.Build();
  options_.method = Method::kAuto;
  s_.method = Method::kAuto;
  ThroughMaterialFit();
  ASSERT_TRUE(ChooseLobeSources(lf_, options_, g_, &s_, &report_).ok());
  ASSERT_EQ(report_.lobe_choices.size(), 2u);  // the floor, then the leaves in no material
  const LobeChoice& c = report_.lobe_choices[0];
  std::printf("noisy floor: %zu held-out samples, cost none %.4f, per-point %.4f, scene %.4f\n",
              c.samples, c.cost_none, c.cost_per_point, c.cost_scene);
  EXPECT_EQ(c.leaves, lf_.leaf_count());
  EXPECT_EQ(c.samples, lf_.leaf_count() * lf_.views / kHeldOutEvery);
  EXPECT_EQ(c.chosen, LobeSource::kScene);
  EXPECT_TRUE(s_.materials[0].specular());
  for (const auto& lobes : s_.lobes) EXPECT_TRUE(lobes.empty());
  EXPECT_EQ(report_.lobe_choices[1].leaves, 0u);
}

// On exact samples each leaf's own Phong lobe is the truth, while the scene's light, from the
// rays alone, sits 3.9 cm off: the per-point lobes predict the held-out views better, so the
// material falls back to them, and then no specular material sees the light.
TEST_F(GlobalFitStages, AutoFallsBackToPerPointLobesThatPredictBetter) {
  options_.method = Method::kAuto;
  s_.method = Method::kAuto;
  ThroughMaterialFit();
  ASSERT_TRUE(ChooseLobeSources(lf_, options_, g_, &s_, &report_).ok());
  const LobeChoice& c = report_.lobe_choices[0];
  std::printf("exact floor: cost none %.4f, per-point %.6f, scene %.4f\n", c.cost_none,
              c.cost_per_point, c.cost_scene);
  EXPECT_EQ(c.chosen, LobeSource::kPerPoint);
  EXPECT_FALSE(s_.materials[0].specular());
  size_t with_lobes = 0;
  for (const auto& lobes : s_.lobes) with_lobes += !lobes.empty();
  EXPECT_EQ(with_lobes, lf_.leaf_count());
  DropUnseenLights(&s_, &report_);
  EXPECT_TRUE(s_.lights.empty());
}

// With no light, auto judges the leaves' own lobes alone: on the floor they predict the
// held-out views' highlight and stay; where the held-out views see the light on the other side
// of the floor, the lobes predict highlights those views do not show, and the leaves lose them.
TEST_F(GlobalFitStages, AutoDropsPerPointLobesTheHeldOutViewsContradict) {
  options_.method = Method::kAuto;
  s_.method = Method::kAuto;
  for (const bool contradicted : {false, true}) {
    if (contradicted) {
      floor_.other_light_in_view = [](uint32_t view) { return IsHeldOutView(view); };
      floor_.other_light_m = Eigen::Vector3d(-0.6, 0.5, 1.2);
    }
    lf_ = floor_.Build();
    GlobalFitState s;
    s.method = Method::kAuto;
    s.normals = EstimateNormals(lf_, options_, g_);
    ASSERT_TRUE(FitPerPoint(lf_, options_, nullptr, &s).ok());
    GroupMaterials(lf_, g_, &s);
    s.materials.assign(s.members.size(), SceneMaterial{});
    GlobalFitReport report;
    ASSERT_TRUE(ChooseLobeSources(lf_, options_, g_, &s, &report).ok());
    const LobeChoice& c = report.lobe_choices[0];
    std::printf("%s: cost none %.4f, per-point %.4f -> %s\n",
                contradicted ? "contradicted" : "agreeing", c.cost_none, c.cost_per_point,
                LobeSourceName(c.chosen));
    size_t with_lobes = 0;
    for (const auto& lobes : s.lobes) with_lobes += !lobes.empty();
    if (contradicted) {
      EXPECT_EQ(c.chosen, LobeSource::kNone);
      EXPECT_EQ(with_lobes, 0u);
    } else {
      EXPECT_EQ(c.chosen, LobeSource::kPerPoint);
      EXPECT_GT(with_lobes, lf_.leaf_count() / 2);
    }
  }
}

// The costs are summed in leaf order: the same for any thread count.
TEST_F(GlobalFitStages, TheLobeChoiceIsTheSameForAnyThreadCount) {
  options_.method = Method::kAuto;
  std::vector<LobeChoice> by_threads[2];
  for (int t : {1, 2}) {
    s_ = GlobalFitState{};
    s_.method = Method::kAuto;
    s_.normals = EstimateNormals(lf_, options_, g_);
    options_.threads = t;
    ThroughMaterialFit();
    GlobalFitReport report;
    ASSERT_TRUE(ChooseLobeSources(lf_, options_, g_, &s_, &report).ok());
    by_threads[t - 1] = report.lobe_choices;
  }
  ASSERT_EQ(by_threads[0].size(), by_threads[1].size());
  for (size_t m = 0; m < by_threads[0].size(); ++m) {
    EXPECT_EQ(by_threads[0][m].cost_none, by_threads[1][m].cost_none);
    EXPECT_EQ(by_threads[0][m].cost_per_point, by_threads[1][m].cost_per_point);
    EXPECT_EQ(by_threads[0][m].cost_scene, by_threads[1][m].cost_scene);
  }
}

// A sky reflected in the floor, brighter towards +x: the environment term finds it, the held-out
// views keep it, and the backgrounds give up its mean, so that the model gives the samples back.
// Without a sky there is nothing to find.
TEST_F(GlobalFitStages, AReflectedSkyIsFittedAndKept) {
  for (const double sky : {0.0, 0.1}) {
    floor_.sky_gradient_rgb = Eigen::Vector3d(sky, 0.5 * sky, 0.25 * sky);
    lf_ = floor_.Build();
    s_ = GlobalFitState{};
    s_.normals = EstimateNormals(lf_, options_, g_);
    ThroughMaterialFit();
    g_.light_refine.min_exponent = 1.0;  // the light on the truth, so the lobe leaves no residual
    RefineLights(lf_, options_, g_, &s_, &report_);
    ASSERT_TRUE(FitEnvironmentTerms(lf_, options_, g_, &s_, &report_).ok());
    ASSERT_EQ(report_.environments.size(), 1u);
    const MaterialEnvironment e = report_.environments[0];
    const Model m = AssembleGlobalModel(&s_, &report_);
    double sum = 0.0;
    for (size_t i = 0; i < lf_.leaf_count(); ++i) {
      for (const LightFieldSample& x : lf_.SamplesOf(i))
        sum += (m.Radiance(i, x.dir_to_camera().cast<double>()) - x.rgb()).squaredNorm();
    }
    const double rms = std::sqrt(sum / (3.0 * lf_.samples.size()));
    std::printf("sky %.2f: held-out cost %.5f -> %.5f, kept %d; model sample RMS %.4f\n", sky,
                e.held_out_before, e.held_out_after, e.kept, rms);
    if (sky == 0.0) {
      for (const Eigen::Vector3f& c : e.term.sh_rgb) EXPECT_LT(c.norm(), 1e-3f);
      continue;
    }
    ASSERT_TRUE(e.kept);
    EXPECT_LT(e.held_out_after, 0.1 * e.held_out_before);  // measured 0.043 against 0.760
    // The sky alone spans up to +-0.09 in red across a leaf's views; measured 0.0079 (the lobe
    // and the light refit beside it).
    EXPECT_LT(rms, 0.015);
  }
}

}  // namespace
}  // namespace lumitree
