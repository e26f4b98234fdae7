#include "scene/environment_fit.h"

#include <ceres/loss_function.h>

#include <Eigen/Cholesky>
#include <algorithm>

#include "util/parallel.h"

namespace lumitree {
namespace {

// The constant band is the backgrounds': the fit has the other bands.
constexpr int kFree = kEnvironmentCoefficients - 1;
using Vec = Eigen::Matrix<double, kFree, 1>;
using Mat = Eigen::Matrix<double, kFree, kFree>;
// Reweighted least squares with the Huber loss of the material fit (its scale, in linear RGB):
// the lights' lobes leave large residuals where their shape misses a highlight, and those must
// not bend the environment.
constexpr int kReweightings = 4;
// At least this many samples a free coefficient before a material's term is fitted.
constexpr size_t kMinSamplesPerCoefficient = 20;
// A ridge, relative to the mean diagonal, that keeps directions no view reflects to near zero.
constexpr double kRidge = 1e-3;

// A leaf of a specular material: what it predicts without the term.
struct LeafContext {
  Eigen::Vector3d normal, background;
  std::vector<LitDirection> lit;
  const SceneMaterial* material;

  Eigen::Vector3d Lights(const Eigen::Vector3d& v) const {
    const double f = FixedLightsFalloff(material->shape, normal.data(), v.data(), lit,
                                        static_cast<double>(material->exponent));
    return material->specular_rgb.cast<double>() * f;
  }
};

Vec FreeWeights(const Eigen::Vector3d& normal, const Eigen::Vector3d& v) {
  double w[kEnvironmentCoefficients];
  EnvironmentWeights(normal, v, w);
  return Eigen::Map<const Vec>(w + 1);
}

// Per free coefficient and channel, what one unit of the scene's environment there adds to the
// material's samples: its specular colour times its lobe's zonal coefficient (PrefilteredFor).
using Coefficients = Eigen::Matrix<double, kFree, 3>;
Coefficients ReflectanceOf(const SceneMaterial& m) {
  SceneEnvironment unit;
  unit.present = true;
  for (Eigen::Vector3f& c : unit.sh_rgb) c.setOnes();
  const EnvironmentTerm t =
      PrefilteredFor(unit, m.specular_rgb, m.shape, static_cast<double>(m.exponent));
  Coefficients a;
  for (int k = 0; k < kFree; ++k) a.row(k) = t.sh_rgb[k + 1].cast<double>().transpose();
  return a;
}

// A fitted sample: its weights, and the residual the lights leave.
struct FitSample {
  Vec w;
  Eigen::Vector3d x;
};

struct LeafSamples {
  size_t leaf, material;
  LeafContext ctx;
  std::vector<FitSample> fit;
  Vec mean_w = Vec::Zero();  // unweighted, over `fit`
};

std::vector<LeafSamples> Gather(const LightField& lf, const EnvironmentFitInput& in, size_t m) {
  std::vector<LeafSamples> out;
  for (size_t leaf : in.members[m]) {
    LeafSamples ls{
        leaf,
        m,
        {in.scene.normal[leaf].cast<double>(), in.scene.background_rgb[leaf].cast<double>(),
         LitDirections(in.scene, leaf), &in.materials[m]},
        {}};
    for (const LightFieldSample& s : lf.SamplesOf(leaf)) {
      if (IsHeldOutView(s.view())) continue;
      if (s.rgb().cast<double>().maxCoeff() >= in.clip_level - kClipTolerance) continue;
      const Eigen::Vector3d v = s.dir_to_camera().cast<double>();
      ls.fit.push_back({FreeWeights(ls.ctx.normal, v),
                        s.rgb().cast<double>() - ls.ctx.background - ls.ctx.Lights(v)});
      ls.mean_w += ls.fit.back().w;
    }
    if (ls.fit.size() < 2) continue;
    ls.mean_w /= static_cast<double>(ls.fit.size());
    out.push_back(std::move(ls));
  }
  return out;
}

// One weighted solve for the scene's environment, per channel: each leaf's samples about their
// weighted means, each material's weights scaled by its reflectance.
Coefficients Solve(const std::vector<LeafSamples>& leaves, const std::vector<Coefficients>& refl,
                   const std::vector<std::vector<double>>& weight) {
  std::array<Mat, 3> normal;
  for (Mat& n : normal) n.setZero();
  Coefficients rhs = Coefficients::Zero();
  for (size_t j = 0; j < leaves.size(); ++j) {
    double total = 0.0;
    Vec w_mean = Vec::Zero();
    Eigen::Vector3d x_mean = Eigen::Vector3d::Zero();
    for (size_t k = 0; k < leaves[j].fit.size(); ++k) {
      total += weight[j][k];
      w_mean += weight[j][k] * leaves[j].fit[k].w;
      x_mean += weight[j][k] * leaves[j].fit[k].x;
    }
    if (!(total > 0.0)) continue;
    w_mean /= total;
    x_mean /= total;
    const Coefficients& a = refl[leaves[j].material];
    for (size_t k = 0; k < leaves[j].fit.size(); ++k) {
      const Vec d = leaves[j].fit[k].w - w_mean;
      const Eigen::Vector3d x = leaves[j].fit[k].x - x_mean;
      for (int c = 0; c < 3; ++c) {
        const Vec dc = a.col(c).cwiseProduct(d);
        normal[c] += weight[j][k] * dc * dc.transpose();
        rhs.col(c) += weight[j][k] * x(c) * dc;
      }
    }
  }
  Coefficients out;
  for (int c = 0; c < 3; ++c) {
    normal[c].diagonal().array() += kRidge * std::max(normal[c].trace(), 1e-30) / kFree;
    out.col(c) = normal[c].ldlt().solve(rhs.col(c));
  }
  return out;
}

// Huber weights of each sample's residual under the environment `env`, about its leaf's mean.
void Reweight(const std::vector<LeafSamples>& leaves, const std::vector<Coefficients>& refl,
              const Coefficients& env, std::vector<std::vector<double>>* weight) {
  for (size_t j = 0; j < leaves.size(); ++j) {
    const Coefficients c = refl[leaves[j].material].cwiseProduct(env);
    Eigen::Vector3d mean = Eigen::Vector3d::Zero();
    for (const FitSample& s : leaves[j].fit) mean += s.x - c.transpose() * s.w;
    mean /= static_cast<double>(leaves[j].fit.size());
    for (size_t k = 0; k < leaves[j].fit.size(); ++k) {
      const FitSample& s = leaves[j].fit[k];
      const double e = (s.x - c.transpose() * s.w - mean).norm();
      (*weight)[j][k] = e <= kSpecularHuberScale ? 1.0 : kSpecularHuberScale / e;
    }
  }
}

// The held-out samples' cost without the term and with it (the background shifted), for the
// leaves of the material `out` belongs to.
void Judge(const LightField& lf, const EnvironmentFitInput& in, std::span<const LeafSamples> leaves,
           MaterialEnvironment* out) {
  const ceres::HuberLoss loss(kSpecularHuberScale);
  for (size_t j = 0; j < leaves.size(); ++j) {
    const LeafContext& ctx = leaves[j].ctx;
    const Eigen::Vector3d shifted = ctx.background - out->background_shift[j].second.cast<double>();
    for (const LightFieldSample& s : lf.SamplesOf(leaves[j].leaf)) {
      if (!IsHeldOutView(s.view())) continue;
      ++out->held_out_samples;
      const Eigen::Vector3d v = s.dir_to_camera().cast<double>(), obs = s.rgb().cast<double>();
      const Eigen::Vector3d lights = ctx.Lights(v);
      const Eigen::Vector3d with =
          lights + ReflectedEnvironment(out->term, ctx.normal, v).cast<double>();
      out->held_out_before +=
          LossCost(CompressedResidualOf(obs, ctx.background, lights, in.clip_level), loss);
      out->held_out_after +=
          LossCost(CompressedResidualOf(obs, shifted, with, in.clip_level), loss);
    }
  }
}

// The material's share of the scene's environment: its prefiltered term, what its leaves'
// backgrounds give up, and whether its held-out views keep it.
MaterialEnvironment ForMaterial(const LightField& lf, const EnvironmentFitInput& in,
                                const SceneEnvironment& env, std::span<const LeafSamples> leaves) {
  MaterialEnvironment out;
  if (leaves.empty()) return out;
  const SceneMaterial& m = in.materials[leaves.front().material];
  for (const LeafSamples& l : leaves) out.samples += l.fit.size();
  out.term = PrefilteredFor(env, m.specular_rgb, m.shape, static_cast<double>(m.exponent));
  for (const LeafSamples& l : leaves) {
    Eigen::Vector3d shift = Eigen::Vector3d::Zero();
    for (int k = 0; k < kFree; ++k) shift += l.mean_w(k) * out.term.sh_rgb[k + 1].cast<double>();
    out.background_shift.push_back({l.leaf, shift.cast<float>()});
  }
  Judge(lf, in, leaves, &out);
  out.kept = out.held_out_samples > 0 && out.held_out_after < out.held_out_before;
  if (!out.kept) {
    out.term = EnvironmentTerm{};
    out.background_shift.clear();
  }
  return out;
}

}  // namespace

EnvironmentFit FitEnvironment(const LightField& lf, const EnvironmentFitInput& in) {
  EnvironmentFit out;
  out.materials.resize(in.materials.size());
  std::vector<std::vector<LeafSamples>> by_material(in.materials.size());
  ParallelFor(in.materials.size(), in.threads, [&](size_t m) {
    if (in.materials[m].specular()) by_material[m] = Gather(lf, in, m);
  });
  std::vector<LeafSamples> leaves;
  std::vector<Coefficients> refl(in.materials.size(), Coefficients::Zero());
  std::vector<size_t> first(in.materials.size() + 1, 0);
  for (size_t m = 0; m < in.materials.size(); ++m) {
    first[m] = leaves.size();
    if (in.materials[m].specular()) refl[m] = ReflectanceOf(in.materials[m]);
    for (LeafSamples& l : by_material[m]) leaves.push_back(std::move(l));
  }
  first.back() = leaves.size();
  size_t samples = 0;
  for (const LeafSamples& l : leaves) samples += l.fit.size();
  if (samples < kMinSamplesPerCoefficient * kFree) return out;
  std::vector<std::vector<double>> weight(leaves.size());
  for (size_t j = 0; j < leaves.size(); ++j) weight[j].assign(leaves[j].fit.size(), 1.0);
  Coefficients c = Solve(leaves, refl, weight);
  for (int it = 1; it < kReweightings; ++it) {
    Reweight(leaves, refl, c, &weight);
    c = Solve(leaves, refl, weight);
  }
  if (!c.allFinite()) return out;
  SceneEnvironment env;
  env.present = true;
  for (int k = 0; k < kFree; ++k) env.sh_rgb[k + 1] = c.row(k).transpose().cast<float>();
  const std::span<const LeafSamples> all(leaves);
  ParallelFor(in.materials.size(), in.threads, [&](size_t m) {
    out.materials[m] = ForMaterial(lf, in, env, all.subspan(first[m], first[m + 1] - first[m]));
  });
  const bool any = std::any_of(out.materials.begin(), out.materials.end(),
                               [](const MaterialEnvironment& e) { return e.kept; });
  if (any) out.environment = env;
  return out;
}

}  // namespace lumitree
