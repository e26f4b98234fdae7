// The scene's environment (scene/environment_fit.h) on the synthetic floor
// (tests/native/lightfield/synthetic_light_field.h), with no light: two materials of different
// lobes and colours reflect one sky, each blurred by its own lobe, and the fit finds that sky.
#include "scene/environment_fit.h"

#include <gtest/gtest.h>

#include <cstdio>

#include "lightfield/synthetic_light_field.h"

namespace lumitree {
namespace {

// A sky brighter and bluer overhead, redder towards +x, with some band-2 structure.
SceneEnvironment Sky() {
  SceneEnvironment sky;
  sky.present = true;
  sky.sh_rgb[2] = Eigen::Vector3f(0.3f, 0.4f, 0.8f);    // z
  sky.sh_rgb[3] = Eigen::Vector3f(-0.4f, -0.1f, 0.0f);  // -x: redder towards +x
  sky.sh_rgb[6] = Eigen::Vector3f(0.2f, 0.1f, -0.1f);   // 3 z^2 - 1
  sky.sh_rgb[8] = Eigen::Vector3f(0.0f, 0.15f, 0.05f);  // x^2 - y^2
  return sky;
}

struct TwoMaterialFloor {
  testing::GlossyFloor floor;
  SceneMaterial materials[2];
  std::vector<std::vector<size_t>> members{{}, {}};
  LightField lf;
  std::vector<Eigen::Vector3f> normal, background;
  std::vector<uint8_t> visible;
  std::vector<std::vector<PhongLobe>> lobes;

  // Leaves with x < 0 are a broad Phong lobe in neutral grey, the others a sharp Blinn-Phong one
  // in blue; both reflect `sky`, each through its own lobe.
  explicit TwoMaterialFloor(const SceneEnvironment& sky) {
    materials[0].specular_rgb = Eigen::Vector3f(0.6f, 0.6f, 0.6f);
    materials[0].exponent = 30.0f;
    materials[1].specular_rgb = Eigen::Vector3f(1.0f, 2.0f, 8.0f);
    materials[1].exponent = 2000.0f;
    materials[1].shape = LobeShape::kBlinnPhong;
    floor.specular_rgb.setZero();  // no light
    floor.added_rgb = [this, sky](const Eigen::Vector3d& p,
                                  const Eigen::Vector3d& d) -> Eigen::Vector3d {
      const SceneMaterial& m = materials[p.x() < 0.0 ? 0 : 1];
      return ReflectedEnvironment(PrefilteredFor(sky, m.specular_rgb, m.shape, m.exponent),
                                  Eigen::Vector3d::UnitZ(), d)
          .cast<double>();
    };
    lf = floor.Build();
    for (size_t i = 0; i < lf.leaf_count(); ++i) {
      members[lf.leaf_position_m[i].x() < 0.0f ? 0 : 1].push_back(i);
      normal.push_back(Eigen::Vector3f::UnitZ());
      // The backgrounds as the per-point fit leaves them: the floor's colour plus the mean of the
      // sky's reflection over the leaf's samples, which the fit is to take back.
      Eigen::Vector3f mean = Eigen::Vector3f::Zero();
      for (const LightFieldSample& s : lf.SamplesOf(i)) mean += s.rgb();
      background.push_back(mean / static_cast<float>(lf.SamplesOf(i).size()));
    }
    visible.assign(lf.leaf_count(), 0);
    lobes.assign(lf.leaf_count(), {});
  }

  EnvironmentFit Fit() const {
    const MaterialFitInput scene{lf.leaf_position_m, normal, background, visible, lobes, {}};
    return FitEnvironment(lf, {scene, materials, members, kNoClip, 1});
  }
};

TEST(EnvironmentFit, TwoMaterialsOfDifferentLobesShareOneSky) {
  const SceneEnvironment sky = Sky();
  const TwoMaterialFloor f(sky);
  const EnvironmentFit fit = f.Fit();
  ASSERT_TRUE(fit.environment.present);
  ASSERT_EQ(fit.materials.size(), 2u);
  // The constant over each leaf's views is its background's, so each leaf's reflection is held
  // to the truth about its mean over the leaf's samples.
  for (int m = 0; m < 2; ++m) {
    EXPECT_TRUE(fit.materials[m].kept) << m;
    const SceneMaterial& mat = f.materials[m];
    const EnvironmentTerm want = PrefilteredFor(sky, mat.specular_rgb, mat.shape, mat.exponent);
    double worst = 0.0, scale = 0.0;
    for (size_t leaf : f.members[m]) {
      std::vector<Eigen::Vector3f> got, truth;
      Eigen::Vector3f got_mean = Eigen::Vector3f::Zero(), truth_mean = Eigen::Vector3f::Zero();
      for (const LightFieldSample& s : f.lf.SamplesOf(leaf)) {
        const Eigen::Vector3d v = s.dir_to_camera().cast<double>(), n = Eigen::Vector3d::UnitZ();
        got.push_back(ReflectedEnvironment(fit.materials[m].term, n, v));
        truth.push_back(ReflectedEnvironment(want, n, v));
        got_mean += got.back();
        truth_mean += truth.back();
      }
      got_mean /= static_cast<float>(got.size());
      truth_mean /= static_cast<float>(got.size());
      for (size_t k = 0; k < got.size(); ++k) {
        const Eigen::Vector3f a = got[k] - got_mean, b = truth[k] - truth_mean;
        worst = std::max(worst, static_cast<double>((a - b).cwiseAbs().maxCoeff()));
        scale = std::max(scale, static_cast<double>(b.cwiseAbs().maxCoeff()));
      }
    }
    std::printf(
        "material %d: held-out cost %.5f -> %.5f; reflected sky up to %.4f about its mean, "
        "fit off by up to %.5f\n",
        m, fit.materials[m].held_out_before, fit.materials[m].held_out_after, scale, worst);
    // Measured: 0.0341 and 0.0116 about the mean, fitted to within 1.5% and 3.8% of that (the
    // ridge, and harmonics the upper half of the sphere hardly tells apart), and the held-out
    // cost falls to a two-thousandth of what it was.
    EXPECT_GT(scale, 0.01);
    EXPECT_LT(worst, 0.05 * scale);
    EXPECT_LT(fit.materials[m].held_out_after, 0.01 * fit.materials[m].held_out_before);
  }
}

}  // namespace
}  // namespace lumitree
