#include "fit/phong_fit.h"

#include <ceres/ceres.h>
#include <ceres/tiny_solver.h>

#include <Eigen/Dense>
#include <algorithm>
#include <cmath>
#include <numbers>

#include "fit/bounds.h"
#include "fit/highlight_graph.h"
#include "fit/phong_cost.h"
#include "fit/solver_options.h"
#include "geometry/direction_map.h"

namespace lumitree {
namespace {

// The virtual centre may lie outside the observed directions (the thesis, §3.3.2), but not more
// than this far from the brightest member: beyond, the paraboloid is an extrapolation of noise.
constexpr double kMaxCentreShiftRad = 0.6;

// Colour of a lobe with known centre and exponent, per channel by linear least squares over the
// non-clipped observations (weighted), clamped at 0.
Eigen::Vector3d FitColour(const LeafObservations& leaf, const std::vector<int>& members,
                          const Eigen::Vector3d& centre, double n,
                          const Eigen::Vector3d& fallback) {
  Eigen::Vector3d num = Eigen::Vector3d::Zero();
  double den = 0.0;
  for (int i : members) {
    const Observation& o = leaf.obs[i];
    if (o.clipped) continue;
    const double f = PhongFalloff(centre.dot(o.dir), n);
    num += o.weight * f * (o.rgb - leaf.background);
    den += o.weight * f * f;
  }
  // 1e-6: the members' falloff is at most 1, so below this no member sees the lobe.
  if (den < 1e-6) return fallback.cwiseMax(0.0);
  return (num / den).cwiseMax(0.0);
}

}  // namespace

LobeFrame LobeFrame::About(const Eigen::Vector3d& centre) {
  const DirectionFrame f = DirectionFrame::AboutAxis(centre);
  return {f.local_from_world().row(0).transpose(), f.local_from_world().row(1).transpose(),
          f.local_from_world().row(2).transpose()};
}

// The brightest member, and the first centre: a clipped plateau's mean direction is better
// than any one member; otherwise the peak's direction.
std::pair<int, Eigen::Vector3d> PeakAndAxis(const LeafObservations& leaf,
                                            const std::vector<int>& members) {
  int peak = members.front();
  for (int i : members) {
    if (leaf.obs[i].brightness > leaf.obs[peak].brightness) peak = i;
  }
  Eigen::Vector3d axis = Eigen::Vector3d::Zero();
  for (int i : members) {
    if (leaf.obs[i].clipped) axis += leaf.obs[i].dir;
  }
  return {peak, axis.norm() > 0.5 ? axis.normalized() : leaf.obs[peak].dir};
}

// The lobe as a paraboloid in log space (the thesis, §3.3.2): weighted least squares of
// z = ln(excess) = alpha + beta |p|^2 + gamma x + delta y, p in radians about `axis`. Sets the
// centre, n and ln(colour scale) when the fit has full rank and opens downwards.
void FitParaboloid(const LeafObservations& leaf, const std::vector<int>& members,
                   const Eigen::Vector3d& axis, Eigen::Vector3d* centre, double* n, double* log_c) {
  const DirectionFrame frame = DirectionFrame::AboutAxis(axis);
  std::vector<Eigen::Vector4d> rows;
  std::vector<double> z, w;
  for (int i : members) {
    const Observation& o = leaf.obs[i];
    const double excess = o.brightness - leaf.background_brightness;
    if (o.clipped || excess <= 2.0 * leaf.sigma) continue;
    const Eigen::Vector2d p = frame.ToDisk(o.dir) * std::numbers::pi;
    rows.emplace_back(1.0, p.squaredNorm(), p.x(), p.y());
    z.push_back(std::log(excess));
    w.push_back(o.weight * excess * excess);  // d ln(e) = de / e: weight back to brightness units
  }
  if (rows.size() < 4) return;
  Eigen::MatrixXd a(rows.size(), 4);
  Eigen::VectorXd rhs(rows.size());
  for (size_t r = 0; r < rows.size(); ++r) {
    const double sw = std::sqrt(w[r]);
    a.row(r) = sw * rows[r].transpose();
    rhs[r] = sw * z[r];
  }
  Eigen::ColPivHouseholderQR<Eigen::MatrixXd> qr(a);
  qr.setThreshold(1e-9);
  if (qr.rank() != 4) return;
  const Eigen::Vector4d x = qr.solve(rhs);
  const double b = -x[1];
  if (!(b > 0.0 && x.allFinite())) return;
  Eigen::Vector2d p0(x[2] / (2 * b), x[3] / (2 * b));
  if (p0.norm() > kMaxCentreShiftRad) p0 *= kMaxCentreShiftRad / p0.norm();
  *centre = frame.FromDisk(p0 / std::numbers::pi);
  *n = 2.0 * b;
  *log_c = x[0] + b * p0.squaredNorm();
}

// Without a paraboloid: the exponent that takes the peak down to its dimmest lit member.
double FallbackExponent(const LeafObservations& leaf, const std::vector<int>& members, int peak,
                        const Eigen::Vector3d& axis, double peak_excess) {
  double n = 0.0;
  for (int i : members) {
    const Observation& o = leaf.obs[i];
    const double excess = o.brightness - leaf.background_brightness;
    const double c = axis.dot(o.dir);
    if (i == peak || o.clipped || excess <= 0.0 || excess >= peak_excess || c <= 0.0 || c >= 1.0)
      continue;
    n = std::max(n, std::log(excess / peak_excess) / std::log(c));
  }
  return n > 0.0 ? n : 10.0;  // one lit element only: a moderate lobe, refined by the solve
}

PhongLobe EstimateLobe(const LeafObservations& leaf, const std::vector<int>& members) {
  const auto [peak, axis] = PeakAndAxis(leaf, members);
  const double peak_excess = leaf.obs[peak].brightness - leaf.background_brightness;
  double n = 0.0;
  Eigen::Vector3d centre = axis;
  double log_c = std::log(std::max(peak_excess, 1e-6));
  FitParaboloid(leaf, members, axis, &centre, &n, &log_c);
  if (!(n > 0.0)) n = FallbackExponent(leaf, members, peak, axis, peak_excess);
  n = std::clamp(n, kMinExponent, kMaxLobeExponent);
  Eigen::Vector3d chroma = (leaf.obs[peak].rgb - leaf.background).cwiseMax(0.0);
  if (chroma.mean() > 0.0)
    chroma /= chroma.mean();
  else
    chroma = Eigen::Vector3d::Ones();
  const Eigen::Vector3d from_log = std::exp(std::min(log_c, 10.0)) * chroma;
  const Eigen::Vector3d colour = FitColour(leaf, members, centre, n, from_log);
  PhongLobe lobe;
  lobe.centre_dir = centre.cast<float>();
  lobe.exponent = static_cast<float>(n);
  lobe.rgb = (colour.mean() > 0.0 ? colour : from_log).cast<float>();
  return lobe;
}

double WeightedSse(const LeafObservations& leaf, const Eigen::Vector3d& bg,
                   const std::vector<PhongLobe>& lobes) {
  double sse = 0.0;
  for (const auto& o : leaf.obs) {
    Eigen::Vector3d model = bg;
    for (const auto& l : lobes) model += l.Radiance(o.dir).cast<double>();
    Eigen::Vector3d r = model - o.rgb;
    if (o.clipped) r = r.cwiseMin(0.0);
    sse += o.weight * r.squaredNorm();
  }
  return sse;
}

namespace {

// x as LeafLayout packs it, from the background and the lobes' estimates; each lobe's tangent
// frame is about its estimated centre, so the centre starts at a = b = 0.
template <int K>
Eigen::Matrix<double, LeafLayout::Size(K), 1> InitialParameters(const Eigen::Vector3d& bg,
                                                                const std::vector<PhongLobe>& lobes,
                                                                LeafResiduals<K>* f) {
  Eigen::Matrix<double, LeafLayout::Size(K), 1> x;
  x.template segment<3>(LeafLayout::kBackground) = bg;
  for (int k = 0; k < K; ++k) {
    const int o = LeafLayout::Lobe(k);
    f->frames[k] = LobeFrame::About(lobes[k].centre_dir.cast<double>().normalized());
    x.template segment<2>(o + LeafLayout::kTangent).setZero();
    x[o + LeafLayout::kLogExponent] = std::log(static_cast<double>(lobes[k].exponent));
    x.template segment<3>(o + LeafLayout::kRgb) = lobes[k].rgb.cast<double>();
  }
  return x;
}

// Clamps x into the bounds of fit/bounds.h (colours and background non-negative); returns
// whether any value moved.
template <int K>
bool ClampToBounds(Eigen::Matrix<double, LeafLayout::Size(K), 1>* x) {
  const auto before = *x;
  x->template segment<3>(LeafLayout::kBackground) =
      x->template segment<3>(LeafLayout::kBackground).cwiseMax(0.0);
  for (int k = 0; k < K; ++k) {
    const int o = LeafLayout::Lobe(k);
    double& log_n = (*x)[o + LeafLayout::kLogExponent];
    log_n = std::clamp(log_n, std::log(kMinExponent), std::log(kMaxLobeExponent));
    x->template segment<3>(o + LeafLayout::kRgb) =
        x->template segment<3>(o + LeafLayout::kRgb).cwiseMax(0.0).cwiseMin(kMaxSpecularRgb);
    for (int c = 0; c < 2; ++c) {
      double& t = (*x)[o + LeafLayout::kTangent + c];
      t = std::clamp(t, -kMaxCentreTangentOffset, kMaxCentreTangentOffset);
    }
  }
  return *x != before;
}

// Huber at 3 noise levels by IRLS: the weights min(1, delta / |r_i|) for the next solve; returns
// whether any observation is an outlier (otherwise the next solve would repeat this one).
template <int K>
bool ReweightHuber(const LeafObservations& leaf, const std::vector<PhongObservation>& obs,
                   const Eigen::Matrix<double, LeafLayout::Size(K), 1>& x, LeafResiduals<K>* f,
                   std::vector<double>* irls) {
  std::vector<double> residual(3 * obs.size());
  f->irls_weight = nullptr;
  (*f)(x.data(), residual.data());
  bool outliers = false;
  for (size_t i = 0; i < obs.size(); ++i) {
    const double r = Eigen::Map<const Eigen::Vector3d>(&residual[3 * i]).norm();
    const double delta = 3.0 * leaf.sigma * obs[i].sqrt_weight;
    (*irls)[i] = r > delta ? delta / r : 1.0;
    outliers = outliers || r > delta;
  }
  f->irls_weight = irls;
  return outliers;
}

// A bound was active: TinySolver cannot hold it, so this finishes with the bounded Ceres solver
// (same residuals and IRLS weights) from the clamped point. Rare: mostly broad lobes (n near 1)
// whose colour trades off against the background, and clipped plateaus.
template <int K>
bool SolveBounded(const LeafResiduals<K>& f, int max_iterations,
                  Eigen::Matrix<double, LeafLayout::Size(K), 1>* x) {
  ceres::Problem problem;
  double* p = x->data();
  problem.AddResidualBlock(new LeafCostFunction<K>(f), nullptr, p);
  for (int c = 0; c < 3; ++c) problem.SetParameterLowerBound(p, LeafLayout::kBackground + c, 0.0);
  for (int k = 0; k < K; ++k) {
    const int o = LeafLayout::Lobe(k);
    for (int c = 0; c < 2; ++c) {
      problem.SetParameterLowerBound(p, o + LeafLayout::kTangent + c, -kMaxCentreTangentOffset);
      problem.SetParameterUpperBound(p, o + LeafLayout::kTangent + c, kMaxCentreTangentOffset);
    }
    problem.SetParameterLowerBound(p, o + LeafLayout::kLogExponent, std::log(kMinExponent));
    problem.SetParameterUpperBound(p, o + LeafLayout::kLogExponent, std::log(kMaxLobeExponent));
    for (int c = 0; c < 3; ++c) {
      problem.SetParameterLowerBound(p, o + LeafLayout::kRgb + c, 0.0);
      problem.SetParameterUpperBound(p, o + LeafLayout::kRgb + c, kMaxSpecularRgb);
    }
  }
  // One thread: leaves are already parallel.
  const SolverOptions options{.max_iterations = max_iterations, .threads = 1};
  ceres::Solver::Summary summary;
  ceres::Solve(options.ToCeres(), &problem, &summary);
  return summary.IsSolutionUsable() && x->allFinite();
}

// The lobes back from x; false if any value is not finite.
template <int K>
bool ExtractLobes(const LeafResiduals<K>& f, const Eigen::Matrix<double, LeafLayout::Size(K), 1>& x,
                  std::vector<PhongLobe>* lobes) {
  for (int k = 0; k < K; ++k) {
    const int o = LeafLayout::Lobe(k);
    PhongLobe l;
    l.centre_dir =
        LobeCentre(f.frames[k], x.data() + o + LeafLayout::kTangent).template cast<float>();
    l.exponent = static_cast<float>(std::exp(x[o + LeafLayout::kLogExponent]));
    l.rgb = x.template segment<3>(o + LeafLayout::kRgb).template cast<float>();
    if (!l.centre_dir.allFinite() || !l.rgb.allFinite() || !std::isfinite(l.exponent)) return false;
    (*lobes)[k] = l;
  }
  return true;
}

template <int K>
bool Solve(const LeafObservations& leaf, Eigen::Vector3d* bg, std::vector<PhongLobe>* lobes,
           int max_iterations, std::atomic<uint64_t>* counters_bounded) {
  std::vector<PhongObservation> obs;
  obs.reserve(leaf.obs.size());
  for (const auto& o : leaf.obs) obs.push_back({o.dir, o.rgb, std::sqrt(o.weight), o.clipped});
  std::vector<double> irls(obs.size(), 1.0);
  LeafResiduals<K> f;
  f.observations = &obs;
  f.irls_weight = &irls;
  auto x = InitialParameters<K>(*bg, *lobes, &f);
  const LeafResiduals<K>& cost = f;  // analytic Jacobian (phong_cost.h)
  ceres::TinySolver<LeafResiduals<K>> solver;
  solver.options.max_num_iterations = max_iterations;
  // Stop once a step changes the parameters by less than 1e-6 relative (TinySolver's default is
  // 1e-8): far below what noise and the half-width resolve, and it saves the last iterations.
  solver.options.parameter_tolerance = 1e-6;
  // A solve, Huber reweighting, a second solve (Cycles fireflies and anti-aliased edges then do
  // not drag the lobes); `cost` refers to f, so reweighting f reweights the next solve.
  bool bound_hit = false;
  for (int pass = 0; pass < 2; ++pass) {
    solver.Solve(cost, &x);
    if (!x.allFinite()) return false;
    bound_hit = ClampToBounds<K>(&x) || bound_hit;
    if (pass == 1 || !ReweightHuber<K>(leaf, obs, x, &f, &irls)) break;
  }
  if (bound_hit) {
    if (counters_bounded) ++*counters_bounded;
    if (!SolveBounded<K>(f, max_iterations, &x)) return false;
  }
  if (!ExtractLobes<K>(f, x, lobes)) return false;
  *bg = x.template segment<3>(LeafLayout::kBackground);
  return true;
}

bool SolveAny(const LeafObservations& leaf, Eigen::Vector3d* bg, std::vector<PhongLobe>* lobes,
              int max_iterations, FitCounters* counters) {
  std::atomic<uint64_t>* bounded = counters ? &counters->bounded_solves : nullptr;
  switch (lobes->size()) {
    case 1:
      return Solve<1>(leaf, bg, lobes, max_iterations, bounded);
    case 2:
      return Solve<2>(leaf, bg, lobes, max_iterations, bounded);
    default:
      return false;
  }
}

double Bic(double sse, size_t residuals, size_t lobes) {
  const double m = static_cast<double>(residuals);
  // The SSE floor (1e-12 per residual) keeps ln finite for noise-free synthetic data.
  return m * std::log(std::max(sse, 1e-12 * m) / m) + (3.0 + 7.0 * lobes) * std::log(m);
}

}  // namespace

namespace {

// Detection (the thesis, §3.3.1): peaks and their groups, and the members of each group whose
// peak is significant, brightest first, at most `max_lobes`. Tolerance for "equal brightness":
// float rounding only, so true plateaus (clipping) are flat and noisy slopes are not.
std::vector<std::vector<int>> DetectHighlights(const LeafObservations& leaf, double threshold,
                                               int max_lobes) {
  std::vector<Eigen::Vector2d> pos;
  std::vector<double> brightness;
  for (const auto& o : leaf.obs) {
    pos.push_back(o.disk);
    brightness.push_back(o.brightness);
  }
  const double tol = 1e-7 * std::max(1.0, *std::max_element(brightness.begin(), brightness.end()));
  const NeighbourGraph graph = BuildNeighbourGraph(pos);
  std::vector<int> peaks = FindPeaks(graph, brightness, tol);
  const std::vector<int> group = GroupByFallingGradients(graph, brightness, peaks, tol);
  std::vector<std::pair<double, std::vector<int>>> groups;
  for (size_t k = 0; k < peaks.size(); ++k) {
    std::vector<int> members;
    for (size_t i = 0; i < leaf.obs.size(); ++i) {
      if (group[i] == static_cast<int>(k)) members.push_back(static_cast<int>(i));
    }
    if (members.empty()) continue;
    const double top = brightness[peaks[k]];
    if (top <= threshold) continue;
    // A lobe needs support: at least two significant members. One bright element (a firefly, or
    // a highlight one view grazed) fixes none of a lobe's 7 parameters but its height.
    int significant = 0;
    for (int i : members) significant += brightness[i] > threshold;
    if (significant < 2) continue;
    groups.emplace_back(top, std::move(members));
  }
  std::sort(groups.begin(), groups.end(),
            [](const auto& a, const auto& b) { return a.first > b.first; });
  if (groups.size() > static_cast<size_t>(max_lobes)) groups.resize(max_lobes);
  std::vector<std::vector<int>> out;
  for (auto& g : groups) out.push_back(std::move(g.second));
  return out;
}

// Solves all lobes with the background; while a solve fails, drops the weakest and tries again.
void SolveWithFallback(const LeafObservations& leaf, const PhongFitOptions& options,
                       FitCounters* counters, std::vector<PhongLobe>* lobes, Eigen::Vector3d* bg) {
  while (!lobes->empty()) {
    if (counters) ++counters->solves;
    Eigen::Vector3d b = *bg;
    std::vector<PhongLobe> fitted = *lobes;
    if (SolveAny(leaf, &b, &fitted, options.max_iterations, counters)) {
      *lobes = fitted;
      *bg = b;
      return;
    }
    if (counters) ++counters->fallbacks;
    lobes->pop_back();  // the weakest
  }
}

// One highlight found twice (two local maxima on one broad or noisy lobe): centres closer than
// the broader lobe's half-width are one lobe. Merges them (colours add) and refits.
void MergeDuplicate(const LeafObservations& leaf, const PhongFitOptions& options,
                    FitCounters* counters, std::vector<PhongLobe>* lobes, Eigen::Vector3d* bg) {
  if (lobes->size() != 2) return;
  const PhongLobe &l0 = (*lobes)[0], &l1 = (*lobes)[1];
  const double broad_n = std::min(l0.exponent, l1.exponent);
  const double half_width = std::acos(std::pow(0.5, 1.0 / broad_n));
  const Eigen::Vector3d c0 = l0.centre_dir.cast<double>(), c1 = l1.centre_dir.cast<double>();
  if (!(std::atan2(c0.cross(c1).norm(), c0.dot(c1)) < half_width)) return;
  std::vector<PhongLobe> merged = {l0};
  merged[0].rgb += l1.rgb;
  Eigen::Vector3d b = *bg;
  if (counters) ++counters->solves;
  if (SolveAny(leaf, &b, &merged, options.max_iterations, counters)) {
    *lobes = merged;
    *bg = b;
  } else {
    lobes->resize(1);
  }
}

// auto: keeps the first k lobes for the k with the least BIC.
void SelectByBic(const LeafObservations& leaf, FitCounters* counters, std::vector<PhongLobe>* lobes,
                 Eigen::Vector3d* bg) {
  if (lobes->empty()) return;
  const size_t residuals = 3 * leaf.obs.size();
  size_t best_k = lobes->size();
  double best = Bic(WeightedSse(leaf, *bg, *lobes), residuals, lobes->size());
  for (size_t k = 0; k < lobes->size(); ++k) {
    const std::vector<PhongLobe> fewer(lobes->begin(), lobes->begin() + k);
    // Without the lobes, the robust background is the right reference, not the one fitted under
    // them.
    const Eigen::Vector3d b = k == 0 ? leaf.background : *bg;
    const double bic = Bic(WeightedSse(leaf, b, fewer), residuals, k);
    if (bic < best) {
      best = bic;
      best_k = k;
    }
  }
  if (best_k == lobes->size()) return;
  if (counters) counters->rejected_by_bic += lobes->size() - best_k;
  lobes->resize(best_k);
  if (best_k == 0) *bg = leaf.background;
}

}  // namespace

PhongFitResult FitPhongLeaf(const LeafObservations& leaf, const PhongFitOptions& options,
                            FitCounters* counters) {
  PhongFitResult result;
  result.background = leaf.background;
  if (counters) ++counters->leaves;
  if (leaf.obs.empty()) return result;
  const double threshold = leaf.background_brightness + kPeakSigmas * leaf.sigma;
  bool any_above = false;
  for (const auto& o : leaf.obs) any_above |= o.brightness > threshold;
  if (!any_above) {  // the cheap skip: nothing here a lobe could explain
    if (counters) ++counters->skipped_flat;
    return result;
  }
  std::vector<PhongLobe> lobes;
  for (const auto& members : DetectHighlights(leaf, threshold, options.max_lobes))
    lobes.push_back(EstimateLobe(leaf, members));
  Eigen::Vector3d bg = leaf.background;
  SolveWithFallback(leaf, options, counters, &lobes, &bg);
  // Brightest first; lobes that ended below the significance level carry nothing we can tell
  // from noise.
  std::erase_if(lobes,
                [&](const PhongLobe& l) { return !(l.rgb.mean() > kPeakSigmas * leaf.sigma); });
  std::sort(lobes.begin(), lobes.end(),
            [](const PhongLobe& a, const PhongLobe& b) { return a.rgb.sum() > b.rgb.sum(); });
  MergeDuplicate(leaf, options, counters, &lobes, &bg);
  if (options.select_by_bic) SelectByBic(leaf, counters, &lobes, &bg);
  result.background = bg;
  result.lobes = lobes;
  return result;
}

}  // namespace lumitree
