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

// A fitted sample: its weights, and the residual the lights leave.
struct FitSample {
  Vec w;
  Eigen::Vector3d x;
};

struct LeafSamples {
  size_t leaf;
  LeafContext ctx;
  std::vector<FitSample> fit;
  Vec mean_w = Vec::Zero();  // unweighted, over `fit`
};

std::vector<LeafSamples> Gather(const LightField& lf, const EnvironmentFitInput& in, size_t m) {
  std::vector<LeafSamples> out;
  for (size_t leaf : in.members[m]) {
    LeafSamples ls{
        leaf,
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

// One weighted solve: each leaf's samples about their weighted means, per channel.
Eigen::Matrix<double, kFree, 3> Solve(const std::vector<LeafSamples>& leaves,
                                      const std::vector<std::vector<double>>& weight) {
  Mat normal = Mat::Zero();
  Eigen::Matrix<double, kFree, 3> rhs = Eigen::Matrix<double, kFree, 3>::Zero();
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
    for (size_t k = 0; k < leaves[j].fit.size(); ++k) {
      const Vec d = leaves[j].fit[k].w - w_mean;
      normal += weight[j][k] * d * d.transpose();
      rhs += weight[j][k] * d * (leaves[j].fit[k].x - x_mean).transpose();
    }
  }
  normal.diagonal().array() += kRidge * std::max(normal.trace(), 1e-30) / kFree;
  return normal.ldlt().solve(rhs);
}

// Huber weights of each sample's residual under `c`, about its leaf's weighted mean.
void Reweight(const std::vector<LeafSamples>& leaves, const Eigen::Matrix<double, kFree, 3>& c,
              std::vector<std::vector<double>>* weight) {
  for (size_t j = 0; j < leaves.size(); ++j) {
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

// The held-out samples' cost without the term and with it (the background shifted).
void Judge(const LightField& lf, const EnvironmentFitInput& in,
           const std::vector<LeafSamples>& leaves, MaterialEnvironment* out) {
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

MaterialEnvironment FitOne(const LightField& lf, const EnvironmentFitInput& in, size_t m) {
  MaterialEnvironment out;
  const std::vector<LeafSamples> leaves = Gather(lf, in, m);
  for (const LeafSamples& l : leaves) out.samples += l.fit.size();
  if (out.samples < kMinSamplesPerCoefficient * kFree) return out;
  std::vector<std::vector<double>> weight(leaves.size());
  for (size_t j = 0; j < leaves.size(); ++j) weight[j].assign(leaves[j].fit.size(), 1.0);
  Eigen::Matrix<double, kFree, 3> c = Solve(leaves, weight);
  for (int it = 1; it < kReweightings; ++it) {
    Reweight(leaves, c, &weight);
    c = Solve(leaves, weight);
  }
  if (!c.allFinite()) return out;
  out.term.present = true;
  for (int k = 0; k < kFree; ++k) out.term.sh_rgb[k + 1] = c.row(k).transpose().cast<float>();
  for (const LeafSamples& l : leaves)
    out.background_shift.push_back({l.leaf, (c.transpose() * l.mean_w).cast<float>()});
  Judge(lf, in, leaves, &out);
  out.kept = out.held_out_samples > 0 && out.held_out_after < out.held_out_before;
  if (!out.kept) {
    out.term = EnvironmentTerm{};
    out.background_shift.clear();
  }
  return out;
}

}  // namespace

std::vector<MaterialEnvironment> FitEnvironments(const LightField& lf,
                                                 const EnvironmentFitInput& in) {
  std::vector<MaterialEnvironment> out(in.materials.size());
  ParallelFor(in.materials.size(), in.threads, [&](size_t m) {
    if (in.materials[m].specular()) out[m] = FitOne(lf, in, m);
  });
  return out;
}

}  // namespace lumitree
