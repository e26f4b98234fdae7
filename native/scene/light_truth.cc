#include "scene/light_truth.h"

#include <algorithm>
#include <cmath>

#include "io/json_fields.h"

namespace lumitree {
namespace {

constexpr double kRadToDeg = 180.0 / M_PI;

bool ShinesOneWay(const std::string& type) { return type != "POINT"; }

Eigen::Vector3d Vector3(JsonFields& f, const nlohmann::json& obj, std::string_view key,
                        const std::string& field, const NumberRange& range) {
  Eigen::Vector3d v = Eigen::Vector3d::Zero();
  const nlohmann::json* a = f.Array(obj, key, field + "." + std::string(key), true);
  if (!a) return v;
  if (a->size() != 3) {
    f.Fail(field + "." + std::string(key), "must hold 3 numbers");
    return v;
  }
  for (int i = 0; i < 3; ++i)
    v(i) = f.NumberValue((*a)[i], field + "." + std::string(key) + "[" + std::to_string(i) + "]",
                         range);
  return v;
}

// The unit direction `key` of light object `obj`: a non-zero 3-vector, normalised.
Eigen::Vector3d UnitVector3(JsonFields& f, const nlohmann::json& obj, const char* key,
                            const std::string& field) {
  Eigen::Vector3d v = Vector3(f, obj, key, field, {-1e9, 1e9});
  if (!f.failed() && !(v.norm() > 0.0)) f.Fail(field + "." + key, "must not be 0");
  return v.normalized();
}

TruthLight ReadOne(JsonFields& f, const nlohmann::json& l, const std::string& field) {
  const NumberRange any{-1e9, 1e9};
  // Each error names the light's field: "lumitree.truth.lights[k].key".
  const auto at = [&](const char* key) { return field + "." + key; };
  TruthLight t;
  t.name = f.String(l, "name", at("name"), {}, std::string());
  t.type = f.String(l, "type", at("type"), {"POINT", "SPOT", "AREA", "SUN"});
  t.position_m = Vector3(f, l, "position", field, any);
  if (ShinesOneWay(t.type)) {
    t.direction = UnitVector3(f, l, "direction", field);
  }
  t.radius_m = f.Number(l, "radius_m", at("radius_m"), {0.0, 1e9}, 0.0);
  t.angular_diameter_rad =
      f.Number(l, "angular_diameter_rad", at("angular_diameter_rad"), {0.0, M_PI}, 0.0);
  if (t.type == "SPOT") {
    t.spot_angle_rad = f.Number(l, "spot_angle_rad", at("spot_angle_rad"), {0.0, M_PI});
    t.spot_blend = f.Number(l, "spot_blend", at("spot_blend"), {0.0, 1.0});
  }
  if (t.type == "AREA") {
    t.shape = f.String(l, "shape", at("shape"), {"SQUARE", "RECTANGLE", "DISK", "ELLIPSE"});
    const nlohmann::json* size = f.Array(l, "size_m", at("size_m"), true);
    if (size && size->size() != 2) f.Fail(at("size_m"), "must hold 2 numbers");
    for (int i = 0; size && !f.failed() && i < 2; ++i)
      t.size_m(i) =
          f.NumberValue((*size)[i], field + ".size_m[" + std::to_string(i) + "]", {0.0, 1e9});
    if (!f.failed() && l.contains("x_axis")) t.x_axis = UnitVector3(f, l, "x_axis", field);
  }
  return t;
}

// The unit direction towards a light as seen from `centre`.
Eigen::Vector3d Towards(const TruthLight& t, const Eigen::Vector3d& centre) {
  if (t.type == "SUN") return -t.direction;
  return (t.position_m - centre).normalized();
}

Eigen::Vector3d Towards(const SceneLight& l, const Eigen::Vector3d& centre) {
  if (l.type == LightType::kDirectional) return l.direction.cast<double>().normalized();
  return (l.position_m.cast<double>() - centre).normalized();
}

double AngleDeg(const Eigen::Vector3d& a, const Eigen::Vector3d& b) {
  return std::atan2(a.cross(b).norm(), a.dot(b)) * kRadToDeg;
}

// What the estimate's penumbrae measured, beside a true area light's shape where both have one.
void AddPenumbra(const TruthLight& t, const SceneLight& e, nlohmann::json* j) {
  const PenumbraEmitter& p = e.penumbra;
  if (!p.measured()) return;
  (*j)["estimated_penumbra_radius_m"] = p.radius_m;
  if (!p.rectangle()) return;
  (*j)["estimated_penumbra_size_m"] = {p.long_m, p.short_m};
  const Eigen::Vector3d truth_long = t.LongAxis();
  if (t.type != "AREA" || truth_long.isZero()) return;
  // Both are lines: the angle between them is at most 90 degrees.
  const double angle = AngleDeg(p.long_axis.cast<double>().normalized(), truth_long);
  (*j)["penumbra_long_axis_error_deg"] = std::min(angle, 180.0 - angle);
}

nlohmann::json MatchJson(const TruthLight& t, const SceneLight& e, double angle_deg,
                         size_t estimate, const Eigen::Vector3d& centre) {
  const bool point = e.has_position();
  nlohmann::json j = {{"estimate", estimate},
                      {"estimated_type", LightTypeName(e.type)},
                      {"direction_error_deg", angle_deg}};
  const bool aimed = e.type == LightType::kArea || e.type == LightType::kSpot;
  if (aimed && t.type != "POINT" && t.type != "SUN")
    j["normal_error_deg"] = AngleDeg(e.direction.cast<double>().normalized(), t.direction);
  if (e.type == LightType::kSpot) {
    j["estimated_spot_angle_rad"] = 2.0 * std::acos(static_cast<double>(e.spot_cos_half_angle));
    j["estimated_spot_blend"] = e.spot_blend;
  }
  if (point && t.type != "SUN") {
    const double error = (e.position_m.cast<double>() - t.position_m).norm();
    j["position_error_m"] = error;
    j["relative_position_error"] = error / std::max((t.position_m - centre).norm(), 1e-9);
    j["estimated_radius_m"] = e.radius_m;
  }
  if (!point) j["estimated_angular_diameter_rad"] = 2.0 * e.angular_radius_rad;
  AddPenumbra(t, e, &j);
  return j;
}

}  // namespace

Eigen::Vector3d TruthLight::LongAxis() const {
  if (x_axis.isZero() || size_m.x() >= size_m.y()) return x_axis;
  return direction.cross(x_axis).normalized();
}

double TruthLight::EquivalentDiscRadius() const {
  const double area = shape == "DISK" || shape == "ELLIPSE" ? 0.25 * M_PI * size_m.x() * size_m.y()
                                                            : size_m.x() * size_m.y();
  return std::sqrt(area / M_PI);
}

Result<std::vector<TruthLight>> ReadTruthLights(const nlohmann::json& lumitree_block,
                                                const std::string& file) {
  JsonFields f(file);
  std::vector<TruthLight> out;
  const nlohmann::json* truth = f.Object(lumitree_block, "truth", "lumitree", true);
  const nlohmann::json* lights =
      truth ? f.Array(*truth, "lights", "lumitree.truth", true) : nullptr;
  if (lights) {
    for (size_t k = 0; k < lights->size() && !f.failed(); ++k) {
      const std::string field = "lumitree.truth.lights[" + std::to_string(k) + "]";
      if (!(*lights)[k].is_object()) {
        f.Fail(field, "must be an object");
        break;
      }
      out.push_back(ReadOne(f, (*lights)[k], field));
    }
  }
  if (f.failed()) return f.status();
  return out;
}

nlohmann::json LightsAgainstTruth(std::span<const TruthLight> truth,
                                  std::span<const SceneLight> estimated,
                                  const Eigen::Vector3d& centre_m) {
  struct Pair {
    double angle_deg;
    size_t t, e;
  };
  std::vector<Pair> pairs;
  for (size_t t = 0; t < truth.size(); ++t) {
    for (size_t e = 0; e < estimated.size(); ++e)
      pairs.push_back(
          {AngleDeg(Towards(truth[t], centre_m), Towards(estimated[e], centre_m)), t, e});
  }
  std::stable_sort(pairs.begin(), pairs.end(),
                   [](const Pair& a, const Pair& b) { return a.angle_deg < b.angle_deg; });
  std::vector<bool> truth_taken(truth.size(), false), estimate_taken(estimated.size(), false);
  std::vector<nlohmann::json> match(truth.size());
  size_t matched = 0;
  for (const Pair& p : pairs) {
    if (truth_taken[p.t] || estimate_taken[p.e]) continue;
    truth_taken[p.t] = estimate_taken[p.e] = true;
    match[p.t] = MatchJson(truth[p.t], estimated[p.e], p.angle_deg, p.e, centre_m);
    ++matched;
  }
  nlohmann::json lights = nlohmann::json::array();
  for (size_t t = 0; t < truth.size(); ++t) {
    nlohmann::json j = {{"name", truth[t].name}, {"type", truth[t].type}};
    if (truth[t].type == "SUN") {
      j["angular_diameter_rad"] = truth[t].angular_diameter_rad;
    } else if (truth[t].type == "AREA") {
      j["shape"] = truth[t].shape;
      j["size_m"] = {truth[t].size_m.x(), truth[t].size_m.y()};
      if (!truth[t].x_axis.isZero())
        j["x_axis"] = {truth[t].x_axis.x(), truth[t].x_axis.y(), truth[t].x_axis.z()};
      j["radius_m"] = truth[t].EquivalentDiscRadius();
    } else {
      j["radius_m"] = truth[t].radius_m;
    }
    if (truth[t].type == "SPOT") {
      j["spot_angle_rad"] = truth[t].spot_angle_rad;
      j["spot_blend"] = truth[t].spot_blend;
    }
    j["match"] = truth_taken[t] ? match[t] : nlohmann::json();
    lights.push_back(j);
  }
  return {{"true", truth.size()},
          {"estimated", estimated.size()},
          {"matched", matched},
          {"lights", lights}};
}

}  // namespace lumitree
