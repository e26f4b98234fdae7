#include "appearance/global_appearance.h"

#include <algorithm>
#include <cmath>
#include <nlohmann/json.hpp>

#include "util/check.h"

namespace lumitree {

GlobalAppearance::GlobalAppearance(Method method, std::vector<SceneLight> lights,
                                   std::vector<SceneMaterial> materials, bool with_fallback)
    : method_(method), lights_(std::move(lights)), materials_(std::move(materials)) {
  if (with_fallback) fallback_.emplace(method);
}

void GlobalAppearance::AddLeaf(const Eigen::Vector3f& normal, uint16_t material,
                               uint8_t visible_lights, const std::vector<PhongLobe>& lobes) {
  // What the reader checks of a model file (ReadLeafData), so that no writer makes one it refuses.
  LUMITREE_CHECK(material == kNoMaterial || material < materials_.size());
  LUMITREE_CHECK(lights_.size() >= 8 || (visible_lights >> lights_.size()) == 0);
  if (has_leaf_data()) {
    normal_.push_back(EncodeOctahedral(normal));
    material_.push_back(material);
    visible_.push_back(visible_lights);
  }
  if (fallback_)
    fallback_->AddLeaf(UsesGlobalLobesFor(material) ? std::vector<PhongLobe>{} : lobes);
}

void GlobalAppearance::SetEnvironment(const SceneEnvironment& environment,
                                      std::vector<bool> reflected_by) {
  LUMITREE_CHECK(reflected_by.size() == materials_.size());
  scene_environment_ = SceneEnvironment{};
  reflects_environment_.clear();
  environment_.clear();
  const bool any = std::find(reflected_by.begin(), reflected_by.end(), true) != reflected_by.end();
  if (!environment.present || !any) return;
  scene_environment_ = environment;
  reflects_environment_ = std::move(reflected_by);
  environment_.resize(materials_.size());
  for (size_t m = 0; m < materials_.size(); ++m) {
    const SceneMaterial& mat = materials_[m];
    if (reflects_environment_[m] && mat.specular()) {
      environment_[m] = PrefilteredFor(environment, mat.specular_rgb, mat.shape,
                                       static_cast<double>(mat.exponent));
    }
  }
}

bool GlobalAppearance::UsesGlobalLobes(size_t leaf) const {
  return has_leaf_data() && UsesGlobalLobesFor(material_[leaf]);
}

std::vector<PhongLobe> GlobalAppearance::DisplayLobes(size_t leaf,
                                                      std::vector<float>* flat_top_rad) const {
  std::vector<PhongLobe> out;
  if (flat_top_rad) flat_top_rad->clear();
  if (!UsesGlobalLobes(leaf)) {
    if (fallback_) {
      for (size_t k = 0; k < fallback_->LobeCount(leaf); ++k)
        out.push_back(fallback_->lobe(leaf, k));
    }
    if (flat_top_rad) flat_top_rad->assign(out.size(), 0.0f);
    return out;
  }
  const SceneMaterial& m = materials_[material_[leaf]];
  const Eigen::Vector3f n = normal(leaf);
  const Eigen::Vector3f p = PositionOf(leaf);
  for (size_t k = 0; k < lights_.size(); ++k) {
    if (!(visible_[leaf] & (1u << k))) continue;
    const Eigen::Vector3f l = lights_[k].DirectionFrom(p);
    if (n.dot(l) <= 0.0f) continue;
    PhongLobe lobe;
    lobe.centre_dir = Reflect(l, n).normalized();
    lobe.rgb = m.specular_rgb;
    // Blinn-Phong, GGX and the microfacet lobe as Phong: a quarter of the exponent. The flat top
    // then comes out the same as the half-vector lobe's (FlatTopRad(beta, n / 4) =
    // 2 FlatTopRad(beta / 2, n)) and as GGX's; GGX's longer tails are not shown.
    lobe.exponent = m.shape == LobeShape::kPhong ? m.exponent : std::max(1.0f, 0.25f * m.exponent);
    const double beta = lights_[k].AngularRadiusFrom(p);
    lobe.rgb *= static_cast<float>(
        lights_[k].HighlightWeightAt(p, beta, static_cast<double>(lobe.exponent)));
    if (m.shape == LobeShape::kMicrofacet) {
      // The bell as high as the microfacet lobe at its mirror direction, where masking, Fresnel
      // and 1 / n.v set its height; its off-specular peak is not shown.
      const Eigen::Vector3d nd = n.cast<double>(), ld = l.cast<double>(),
                            vd = lobe.centre_dir.cast<double>();
      lobe.rgb *= static_cast<float>(SpecularFalloff(LobeShape::kMicrofacet, nd.data(), ld.data(),
                                                     vd.data(), double{m.exponent}, 0.0));
    }
    out.push_back(lobe);
    if (flat_top_rad) {
      flat_top_rad->push_back(
          beta > 0.0 ? static_cast<float>(FlatTopRad(beta, static_cast<double>(lobe.exponent)))
                     : 0.0f);
    }
  }
  return out;
}

std::vector<PhongLobe> GlobalAppearance::EffectiveLobes(size_t leaf) const {
  std::vector<float> flat_top;
  std::vector<PhongLobe> out = DisplayLobes(leaf, &flat_top);
  for (size_t k = 0; k < out.size(); ++k) {
    if (!(flat_top[k] > 0.0f)) continue;
    // The bell with the flat-topped lobe's half-width: the flat top plus acos(0.5^(1/n)).
    const double half_rad =
        std::min(1.5, flat_top[k] + std::acos(std::pow(0.5, 1.0 / out[k].exponent)));
    out[k].exponent =
        static_cast<float>(std::max(1.0, std::log(0.5) / std::log(std::cos(half_rad))));
  }
  return out;
}

size_t GlobalAppearance::LobeCount(size_t leaf) const { return DisplayLobes(leaf, nullptr).size(); }

Eigen::Vector3f GlobalAppearance::Radiance(size_t leaf, const Eigen::Vector3f& bg,
                                           const Eigen::Vector3d& dir) const {
  if (!UsesGlobalLobes(leaf)) return fallback_ ? fallback_->Radiance(leaf, bg, dir) : bg;
  return Shade(leaf, bg, dir, normal(leaf), PositionOf(leaf));
}

Eigen::Vector3f GlobalAppearance::RadianceAt(size_t leaf, const Eigen::Vector3f& bg,
                                             const Eigen::Vector3d& dir,
                                             const Eigen::Vector3f& offset_m) const {
  if (!UsesGlobalLobes(leaf)) return fallback_ ? fallback_->Radiance(leaf, bg, dir) : bg;
  return Shade(leaf, bg, dir, normal_gradients_.NormalAt(leaf, normal(leaf), offset_m),
               PositionOf(leaf) + offset_m);
}

Eigen::Vector3f GlobalAppearance::Shade(size_t leaf, const Eigen::Vector3f& bg,
                                        const Eigen::Vector3d& dir, const Eigen::Vector3f& normal,
                                        const Eigen::Vector3f& p) const {
  const SceneMaterial& m = materials_[material_[leaf]];
  const Eigen::Vector3d n = normal.cast<double>();
  Eigen::Vector3f out = bg;
  for (size_t k = 0; k < lights_.size(); ++k) {
    if (!(visible_[leaf] & (1u << k))) continue;
    const Eigen::Vector3d l = lights_[k].DirectionFrom(p).cast<double>();
    const double beta = lights_[k].AngularRadiusFrom(p);
    double f = SpecularFalloff(m.shape, n.data(), l.data(), dir.data(),
                               static_cast<double>(m.exponent), beta);
    f *= lights_[k].HighlightWeightAt(p, beta,
                                      PhongScaleExponent(m.shape, static_cast<double>(m.exponent)));
    out += m.specular_rgb * static_cast<float>(f);
  }
  if (const EnvironmentTerm* env = environment(material_[leaf]))
    out += ReflectedEnvironment(*env, n, dir);
  return out;
}

size_t GlobalAppearance::PayloadBytes() const {
  size_t b = 2 * sizeof(uint8_t) + sizeof(uint16_t) + lights_.size() * kBytesPerLight +
             materials_.size() * kBytesPerMaterial;
  for (const SceneLight& l : lights_) b += l.type == LightType::kSpot ? kBytesPerSpotCone : 0;
  b += normal_.size() * kBytesPerLeaf;
  if (scene_environment_.present)
    b += (kEnvironmentCoefficients - 1) * 3 * sizeof(float) + materials_.size() * sizeof(uint8_t);
  if (has_penumbrae()) b += lights_.size() * kBytesPerPenumbra;
  if (fallback_) b += fallback_->PayloadBytes();
  return b;
}

void GlobalAppearance::Serialize(ByteWriter& out) const {
  out.Put<uint8_t>(static_cast<uint8_t>((fallback_ ? 1 : 0) | (has_leaf_data() ? 2 : 0) |
                                        (scene_environment_.present ? 8 : 0) |
                                        (has_penumbrae() ? 16 : 0)));
  out.Put<uint8_t>(static_cast<uint8_t>(lights_.size()));
  out.Put<uint16_t>(static_cast<uint16_t>(materials_.size()));
  for (const SceneLight& l : lights_) {
    out.Put<uint8_t>(static_cast<uint8_t>(l.type));
    out.PutBytes(l.position_m.data(), 3 * sizeof(float));
    out.PutBytes(l.direction.data(), 3 * sizeof(float));
    out.Put<float>(l.radius_m);
    out.Put<float>(l.angular_radius_rad);
    if (l.type != LightType::kSpot) continue;
    out.Put<float>(l.spot_cos_half_angle);
    out.Put<float>(l.spot_blend);
  }
  for (const SceneMaterial& m : materials_) {
    out.PutBytes(m.specular_rgb.data(), 3 * sizeof(float));
    out.Put<float>(m.exponent);
    out.Put<uint8_t>(static_cast<uint8_t>(m.shape));
    out.PutBytes(m.diffuse_rgb.data(), 3 * sizeof(float));
  }
  if (scene_environment_.present) {
    for (int k = 1; k < kEnvironmentCoefficients; ++k)
      out.PutBytes(scene_environment_.sh_rgb[k].data(), 3 * sizeof(float));
    for (bool r : reflects_environment_) out.Put<uint8_t>(r ? 1 : 0);
  }
  if (has_penumbrae()) {
    for (const SceneLight& l : lights_) {
      out.Put<float>(l.penumbra.radius_m);
      out.Put<float>(l.penumbra.long_m);
      out.Put<float>(l.penumbra.short_m);
      out.PutBytes(l.penumbra.long_axis.data(), 3 * sizeof(float));
    }
  }
  for (size_t i = 0; i < normal_.size(); ++i) {
    out.Put<int16_t>(normal_[i].x());
    out.Put<int16_t>(normal_[i].y());
    out.Put<uint16_t>(material_[i]);
    out.Put<uint8_t>(visible_[i]);
  }
  if (fallback_) fallback_->Serialize(out);
}

namespace {

Status ReadLight(ByteReader& in, SceneLight* l) {
  uint8_t type = 0;
  if (!in.Get(&type) || !in.GetBytes(l->position_m.data(), 3 * sizeof(float)) ||
      !in.GetBytes(l->direction.data(), 3 * sizeof(float)) || !in.Get(&l->radius_m) ||
      !in.Get(&l->angular_radius_rad)) {
    return Status::Error("global payload: truncated lights");
  }
  const bool spot = type == static_cast<uint8_t>(LightType::kSpot);
  if (spot && (!in.Get(&l->spot_cos_half_angle) || !in.Get(&l->spot_blend)))
    return Status::Error("global payload: truncated lights");
  // Area and spot lights shine along a unit normal; a spot's cone is at most a half-space.
  const bool aimed = spot || type == static_cast<uint8_t>(LightType::kArea);
  if (type > 3 || !l->position_m.allFinite() || !l->direction.allFinite() ||
      (aimed && !(std::abs(l->direction.norm() - 1.0f) < 1e-3f)) ||
      !(l->radius_m >= 0.0f && l->radius_m < 1e30f) ||
      !(l->angular_radius_rad >= 0.0f && l->angular_radius_rad <= 1.5707964f) ||
      (spot && !(l->spot_cos_half_angle >= 0.0f && l->spot_cos_half_angle < 1.0f &&
                 l->spot_blend >= 0.0f && l->spot_blend <= 1.0f))) {
    return Status::Error("global payload: invalid light");
  }
  l->type = static_cast<LightType>(type);
  return Status::Ok();
}

Status ReadMaterial(ByteReader& in, SceneMaterial* m) {
  uint8_t shape = 0;
  if (!in.GetBytes(m->specular_rgb.data(), 3 * sizeof(float)) || !in.Get(&m->exponent) ||
      !in.Get(&shape) || !in.GetBytes(m->diffuse_rgb.data(), 3 * sizeof(float))) {
    return Status::Error("global payload: truncated materials");
  }
  if (shape > 3 || !m->specular_rgb.allFinite() || !m->diffuse_rgb.allFinite() ||
      !std::isfinite(m->exponent) || m->exponent < 0) {
    return Status::Error("global payload: invalid material");
  }
  m->shape = static_cast<LobeShape>(shape);
  return Status::Ok();
}

// Harmonic coefficients (RGB), finite and within a bound no fit reaches.
Status ReadCoefficients(ByteReader& in, Eigen::Vector3f* c, int count) {
  for (int k = 0; k < count; ++k) {
    if (!in.GetBytes(c[k].data(), 3 * sizeof(float)))
      return Status::Error("global payload: truncated environment");
    if (!c[k].allFinite() || c[k].cwiseAbs().maxCoeff() > 1e6f)
      return Status::Error("global payload: invalid environment");
  }
  return Status::Ok();
}

}  // namespace

Status GlobalAppearance::ReadEnvironment(ByteReader& in) {
  SceneEnvironment env;
  env.present = true;
  if (Status s = ReadCoefficients(in, env.sh_rgb.data() + 1, kEnvironmentCoefficients - 1); !s.ok())
    return s;
  std::vector<bool> reflected_by(materials_.size());
  for (size_t m = 0; m < materials_.size(); ++m) {
    uint8_t r = 0;
    if (!in.Get(&r) || r > 1)
      return Status::Error("global payload: truncated or invalid environment flags");
    reflected_by[m] = r != 0;
  }
  if (std::find(reflected_by.begin(), reflected_by.end(), true) == reflected_by.end())
    return Status::Error("global payload: an environment no material reflects");
  SetEnvironment(env, std::move(reflected_by));
  return Status::Ok();
}

Status GlobalAppearance::ReadPenumbrae(ByteReader& in) {
  for (SceneLight& l : lights_) {
    PenumbraEmitter& p = l.penumbra;
    if (!in.Get(&p.radius_m) || !in.Get(&p.long_m) || !in.Get(&p.short_m) ||
        !in.GetBytes(p.long_axis.data(), 3 * sizeof(float)))
      return Status::Error("global payload: truncated light penumbrae");
    // Only an area light has a rectangle; a directional light is never measured.
    if (!p.Valid() || (p.rectangle() && l.type != LightType::kArea) ||
        (p.measured() && !l.has_position()))
      return Status::Error("global payload: invalid light penumbra");
  }
  if (!has_penumbrae()) return Status::Error("global payload: penumbrae that measured nothing");
  return Status::Ok();
}

Status GlobalAppearance::ReadLeafData(ByteReader& in, size_t leaves) {
  if (!in.Holds(leaves, kBytesPerLeaf)) return Status::Error("global payload: truncated leaves");
  normal_.resize(leaves);
  material_.resize(leaves);
  visible_.resize(leaves);
  const size_t nl = lights_.size(), nm = materials_.size();
  for (size_t i = 0; i < leaves; ++i) {
    in.Get(&normal_[i].x());
    in.Get(&normal_[i].y());
    in.Get(&material_[i]);
    in.Get(&visible_[i]);
    if ((material_[i] >= nm && material_[i] != kNoMaterial) ||
        (nl < 8 && visible_[i] >= (1u << nl))) {
      return Status::Error("global payload: leaf " + std::to_string(i) +
                           ": invalid material or lights");
    }
  }
  return Status::Ok();
}

Result<std::unique_ptr<Appearance>> GlobalAppearance::Deserialize(Method method, ByteReader& in,
                                                                  size_t leaves) {
  uint8_t flags = 0, nl = 0;
  uint16_t nm = 0;
  if (!in.Get(&flags) || !in.Get(&nl) || !in.Get(&nm))
    return Status::Error("global payload: truncated header");
  if (flags & 4) {
    return Status::Error(
        "global payload: each material's own environment, as an earlier build wrote it: "
        "reconstruct the model again");
  }
  if (flags > 31 || nl > kMaxLights)
    return Status::Error("global payload: bad flags or light count");
  if (((flags & 2) != 0) != (nl > 0 && nm > 0))
    return Status::Error("global payload: leaf data without lights and materials, or the reverse");
  std::vector<SceneLight> lights(nl);
  for (SceneLight& l : lights) {
    if (Status s = ReadLight(in, &l); !s.ok()) return s;
  }
  std::vector<SceneMaterial> materials(nm);
  for (SceneMaterial& m : materials) {
    if (Status s = ReadMaterial(in, &m); !s.ok()) return s;
  }
  auto a = std::make_unique<GlobalAppearance>(method, std::move(lights), std::move(materials),
                                              (flags & 1) != 0);
  if (flags & 8) {
    if (Status s = a->ReadEnvironment(in); !s.ok()) return s;
  }
  if (flags & 16) {
    if (Status s = a->ReadPenumbrae(in); !s.ok()) return s;
  }
  if (flags & 2) {
    if (Status s = a->ReadLeafData(in, leaves); !s.ok()) return s;
  }
  if (flags & 1) {
    auto lobes = LobeAppearance::Deserialize(method, in, leaves);
    if (!lobes.ok()) return lobes.status();
    a->fallback_.emplace(std::move(static_cast<LobeAppearance&>(*lobes.value())));
  }
  return std::unique_ptr<Appearance>(std::move(a));
}

void GlobalAppearance::AttachPositions(std::span<const Eigen::Vector3f> position_m,
                                       double voxel_m) {
  position_m_ = position_m;
  std::vector<Eigen::Vector3f> normals(position_m.size(), Eigen::Vector3f::Zero());
  std::vector<uint16_t> group(position_m.size(), NormalGradients::kNoGroup);
  for (size_t i = 0; i < position_m.size() && has_leaf_data(); ++i) {
    if (!UsesGlobalLobes(i)) continue;
    normals[i] = normal(i);
    group[i] = material_[i];
  }
  normal_gradients_ = NormalGradients(position_m, normals, group, voxel_m);
  ply_slots_ = LobeAppearance::kMinPlyLobes;
  for (size_t i = 0; i < position_m.size(); ++i) ply_slots_ = std::max(ply_slots_, LobeCount(i));
}

std::vector<std::string> GlobalAppearance::PlyFloatNames() const {
  std::vector<std::string> names = LobeAppearance::PlyLobeColumnNames(ply_slots_);
  for (const char* f : {"normal_x", "normal_y", "normal_z", "material"}) names.push_back(f);
  for (size_t k = 0; k < ply_slots_; ++k) names.push_back("lobe" + std::to_string(k) + "_flat_top");
  return names;
}

void GlobalAppearance::PlyFloats(size_t leaf, float* out) const {
  std::vector<float> flat_top;
  const std::vector<PhongLobe> lobes = DisplayLobes(leaf, &flat_top);
  LobeAppearance::WritePlyLobes(lobes, ply_slots_, out);
  float* rest = out + LobeAppearance::PlyLobeColumns(ply_slots_);
  float* tops = rest + 4;
  for (size_t k = 0; k < ply_slots_; ++k) tops[k] = k < flat_top.size() ? flat_top[k] : 0.0f;
  const Eigen::Vector3f n = has_leaf_data() ? normal(leaf) : Eigen::Vector3f::Zero();
  for (int c = 0; c < 3; ++c) rest[c] = n[c];
  // -1: no material (no lights found, or a leaf outside every material).
  rest[3] = has_leaf_data() && material_[leaf] != kNoMaterial ? static_cast<float>(material_[leaf])
                                                              : -1.0f;
}

namespace {

// A light's emitter as its penumbrae measured it, where they did: the disc's radius, and an area
// light's rectangle (its sides, long first, and the long side's direction).
void AddPenumbra(const PenumbraEmitter& p, nlohmann::json* light) {
  if (!p.measured()) return;
  nlohmann::json j = {{"radius_m", p.radius_m}};
  if (p.rectangle()) {
    j["size_m"] = {p.long_m, p.short_m};
    j["long_axis"] = {p.long_axis.x(), p.long_axis.y(), p.long_axis.z()};
  }
  (*light)["penumbra"] = std::move(j);
}

}  // namespace

void GlobalAppearance::DescribeInto(nlohmann::json* info) const {
  nlohmann::json light_list = nlohmann::json::array();
  for (const SceneLight& l : lights_) {
    if (l.type == LightType::kPoint) {
      light_list.push_back({{"type", "point"},
                            {"position", {l.position_m.x(), l.position_m.y(), l.position_m.z()}},
                            {"radius_m", l.radius_m}});
    } else if (l.type == LightType::kArea) {
      light_list.push_back({{"type", "area"},
                            {"position", {l.position_m.x(), l.position_m.y(), l.position_m.z()}},
                            {"normal", {l.direction.x(), l.direction.y(), l.direction.z()}},
                            {"radius_m", l.radius_m}});
    } else if (l.type == LightType::kSpot) {
      // Blender's terms: spot_size the whole cone's angle, spot_blend its rim's share.
      light_list.push_back(
          {{"type", "spot"},
           {"position", {l.position_m.x(), l.position_m.y(), l.position_m.z()}},
           {"direction", {l.direction.x(), l.direction.y(), l.direction.z()}},
           {"radius_m", l.radius_m},
           {"spot_angle_rad", 2.0 * std::acos(static_cast<double>(l.spot_cos_half_angle))},
           {"spot_blend", l.spot_blend}});
    } else {
      light_list.push_back({{"type", "directional"},
                            {"direction", {l.direction.x(), l.direction.y(), l.direction.z()}},
                            {"angular_radius_rad", l.angular_radius_rad}});
    }
    AddPenumbra(l.penumbra, &light_list.back());
  }
  std::vector<size_t> members(materials_.size(), 0);
  size_t global_leaves = 0;
  for (size_t i = 0; has_leaf_data() && i < material_.size(); ++i) {
    if (material(i) != kNoMaterial) ++members[material(i)];
    global_leaves += UsesGlobalLobes(i);
  }
  nlohmann::json material_list = nlohmann::json::array();
  for (size_t k = 0; k < materials_.size(); ++k) {
    const SceneMaterial& mat = materials_[k];
    material_list.push_back(
        {{"index", k},
         {"leaves", members[k]},
         {"diffuse_rgb", {mat.diffuse_rgb.x(), mat.diffuse_rgb.y(), mat.diffuse_rgb.z()}},
         {"specular", mat.specular()},
         {"specular_rgb", {mat.specular_rgb.x(), mat.specular_rgb.y(), mat.specular_rgb.z()}},
         {"exponent", mat.exponent},
         {"shape", LobeShapeName(mat.shape)},
         {"environment", environment(k) != nullptr}});
  }
  (*info)["lights"] = light_list;
  (*info)["materials"] = material_list;
  if (scene_environment_.present) {
    nlohmann::json sh = nlohmann::json::array();
    for (const Eigen::Vector3f& c : scene_environment_.sh_rgb) sh.push_back({c.x(), c.y(), c.z()});
    (*info)["environment"] = {{"degree", kEnvironmentDegree}, {"sh_rgb", sh}};
  }
  (*info)["leaves_with_global_lobes"] = global_leaves;
}

}  // namespace lumitree
