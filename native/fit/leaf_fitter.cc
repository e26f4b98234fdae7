#include "fit/leaf_fitter.h"

#include <optional>
#include <vector>

#include "appearance/diffuse_appearance.h"
#include "appearance/global_appearance.h"
#include "appearance/intuitive_appearance.h"
#include "appearance/lobe_appearance.h"
#include "appearance/raw_appearance.h"
#include "appearance/sh_appearance.h"
#include "appearance/sh_basis.h"
#include "fit/intuitive_fit.h"
#include "fit/sh_fit.h"

namespace lumitree {
namespace {

// raw: keeps every leaf's quadtree (the reference).
class RawFitter final : public LeafFitter {
 public:
  RawFitter(size_t leaves, int edge) : quadtrees_(leaves), edge_(edge) {}
  Eigen::Vector3d FitLeaf(size_t leaf, DirectionQuadtree&& q,
                          const LeafObservations& obs) override {
    quadtrees_[leaf] = std::move(q);
    return obs.background;
  }
  std::unique_ptr<Appearance> Assemble() override {
    auto raw = std::make_unique<RawAppearance>(edge_, DirectionFrame());
    for (const auto& q : quadtrees_) raw->AddLeaf(q);
    return raw;
  }

 private:
  std::vector<DirectionQuadtree> quadtrees_;
  int edge_;
};

// diffuse: the background colour only.
class DiffuseFitter final : public LeafFitter {
 public:
  Eigen::Vector3d FitLeaf(size_t, DirectionQuadtree&&, const LeafObservations& obs) override {
    return obs.background;
  }
  std::unique_ptr<Appearance> Assemble() override { return std::make_unique<DiffuseAppearance>(); }
};

// phong (the thesis, §3.3) and auto (the lobes the information criterion keeps). auto's lobes go
// into the global container without lights; scene/global_fit.h adds lights when it finds them.
class LobeFitter final : public LeafFitter {
 public:
  LobeFitter(bool select_by_bic, size_t leaves, int max_iterations, FitCounters* counters)
      : lobes_(leaves), counters_(counters) {
    options_.select_by_bic = select_by_bic;
    options_.max_iterations = max_iterations;
  }
  Eigen::Vector3d FitLeaf(size_t leaf, DirectionQuadtree&&, const LeafObservations& obs) override {
    PhongFitResult r = FitPhongLeaf(obs, options_, counters_);
    lobes_[leaf] = std::move(r.lobes);
    return r.background;
  }
  std::unique_ptr<Appearance> Assemble() override {
    if (!options_.select_by_bic) {
      auto a = std::make_unique<LobeAppearance>(Method::kPhong);
      for (const auto& l : lobes_) a->AddLeaf(l);
      return a;
    }
    auto a = std::make_unique<GlobalAppearance>(Method::kAuto, std::vector<SceneLight>{},
                                                std::vector<SceneMaterial>{}, true);
    for (const auto& l : lobes_)
      a->AddLeaf(Eigen::Vector3f::UnitZ(), GlobalAppearance::kNoMaterial, 0, l);
    return a;
  }

 private:
  PhongFitOptions options_;
  std::vector<std::vector<PhongLobe>> lobes_;
  FitCounters* counters_;
};

// intuitive (the thesis, §3.2): at most one plateau highlight per leaf.
class IntuitiveFitter final : public LeafFitter {
 public:
  explicit IntuitiveFitter(size_t leaves) : highlights_(leaves) {}
  Eigen::Vector3d FitLeaf(size_t leaf, DirectionQuadtree&&, const LeafObservations& obs) override {
    highlights_[leaf] = FitIntuitiveLeaf(obs);
    return obs.background;
  }
  std::unique_ptr<Appearance> Assemble() override {
    auto a = std::make_unique<IntuitiveAppearance>();
    for (const auto& h : highlights_) a->AddLeaf(h);
    return a;
  }

 private:
  std::vector<std::optional<IntuitiveHighlight>> highlights_;
};

// sh2, sh3: spherical-harmonic coefficients per leaf (the peer).
class ShFitter final : public LeafFitter {
 public:
  ShFitter(int degree, size_t leaves)
      : degree_(degree), per_leaf_(3 * ShCoefficients(degree)), coefficients_(leaves * per_leaf_) {}
  Eigen::Vector3d FitLeaf(size_t leaf, DirectionQuadtree&&, const LeafObservations& obs) override {
    const auto c = FitShLeaf(obs, degree_);
    std::copy(c.begin(), c.end(), coefficients_.begin() + leaf * c.size());
    return obs.background;
  }
  std::unique_ptr<Appearance> Assemble() override {
    auto a = std::make_unique<ShAppearance>(degree_);
    for (size_t i = 0; i * per_leaf_ < coefficients_.size(); ++i)
      a->AddLeaf(coefficients_.data() + i * per_leaf_);
    return a;
  }

 private:
  int degree_;
  size_t per_leaf_;
  std::vector<float> coefficients_;
};

}  // namespace

std::unique_ptr<LeafFitter> MakeRawFitter(const FitOptions& options, size_t leaves, FitCounters*) {
  return std::make_unique<RawFitter>(leaves, options.quadtree_edge);
}
std::unique_ptr<LeafFitter> MakeDiffuseFitter(const FitOptions&, size_t, FitCounters*) {
  return std::make_unique<DiffuseFitter>();
}
std::unique_ptr<LeafFitter> MakePhongFitter(const FitOptions& options, size_t leaves,
                                            FitCounters* counters) {
  return std::make_unique<LobeFitter>(false, leaves, options.max_iterations, counters);
}
std::unique_ptr<LeafFitter> MakeAutoFitter(const FitOptions& options, size_t leaves,
                                           FitCounters* counters) {
  return std::make_unique<LobeFitter>(true, leaves, options.max_iterations, counters);
}
std::unique_ptr<LeafFitter> MakeIntuitiveFitter(const FitOptions&, size_t leaves, FitCounters*) {
  return std::make_unique<IntuitiveFitter>(leaves);
}
std::unique_ptr<LeafFitter> MakeSh2Fitter(const FitOptions&, size_t leaves, FitCounters*) {
  return std::make_unique<ShFitter>(2, leaves);
}
std::unique_ptr<LeafFitter> MakeSh3Fitter(const FitOptions&, size_t leaves, FitCounters*) {
  return std::make_unique<ShFitter>(3, leaves);
}

}  // namespace lumitree
