#include <cstdio>

#include "app/commands.h"
#include "appearance/global_appearance.h"
#include "io/ply_writer.h"
#include "methods/model_reader.h"
#include "methods/registry.h"
#include "util/output_guard.h"

namespace lumitree {

namespace {

// One comment per light of the scene fit (README.md, "Point export (PLY)"), so that a viewer can
// show the estimate beside the capture's truth: "lumitree light point X Y Z RADIUS_M" or
// "lumitree light directional DX DY DZ ANGULAR_RADIUS_RAD" (towards the light, unit) or
// "lumitree light area X Y Z NX NY NZ RADIUS_M" (the unit normal it shines along; a disc) or
// "lumitree light spot X Y Z DX DY DZ RADIUS_M SPOT_ANGLE_RAD SPOT_BLEND" (the unit axis it
// shines along, the whole cone's angle and its blend, as Blender's spot light has them). After
// a light's own line, where its shadows measured its emitter (appearance/penumbra_emitter.h):
// "lumitree penumbra RADIUS_M", or for an area light's rectangle "lumitree penumbra RADIUS_M
// LONG_M SHORT_M AX AY AZ" (its sides, long first, and the long side's unit direction).
std::string PenumbraComment(const PenumbraEmitter& p) {
  char line[200];
  if (p.rectangle()) {
    std::snprintf(line, sizeof(line), "lumitree penumbra %.9g %.9g %.9g %.9g %.9g %.9g", p.radius_m,
                  p.long_m, p.short_m, p.long_axis.x(), p.long_axis.y(), p.long_axis.z());
  } else {
    std::snprintf(line, sizeof(line), "lumitree penumbra %.9g", p.radius_m);
  }
  return line;
}

std::vector<std::string> LightComments(const Appearance& appearance) {
  std::vector<std::string> out;
  const auto* global = dynamic_cast<const GlobalAppearance*>(&appearance);
  if (!global) return out;
  for (const SceneLight& l : global->lights()) {
    char line[200];
    if (l.type == LightType::kPoint) {
      std::snprintf(line, sizeof(line), "lumitree light point %.9g %.9g %.9g %.9g",
                    l.position_m.x(), l.position_m.y(), l.position_m.z(), l.radius_m);
    } else if (l.type == LightType::kArea) {
      std::snprintf(line, sizeof(line), "lumitree light area %.9g %.9g %.9g %.9g %.9g %.9g %.9g",
                    l.position_m.x(), l.position_m.y(), l.position_m.z(), l.direction.x(),
                    l.direction.y(), l.direction.z(), l.radius_m);
    } else if (l.type == LightType::kSpot) {
      std::snprintf(line, sizeof(line),
                    "lumitree light spot %.9g %.9g %.9g %.9g %.9g %.9g %.9g %.9g %.9g",
                    l.position_m.x(), l.position_m.y(), l.position_m.z(), l.direction.x(),
                    l.direction.y(), l.direction.z(), l.radius_m,
                    2.0 * std::acos(static_cast<double>(l.spot_cos_half_angle)), l.spot_blend);
    } else {
      std::snprintf(line, sizeof(line), "lumitree light directional %.9g %.9g %.9g %.9g",
                    l.direction.x(), l.direction.y(), l.direction.z(), l.angular_radius_rad);
    }
    out.push_back(line);
    if (l.penumbra.measured()) out.push_back(PenumbraComment(l.penumbra));
  }
  return out;
}

}  // namespace

Status RunExport(const ExportOptions& o) {
  const std::filesystem::path inputs[] = {o.model};
  if (Status s = CheckNotAnInput(o.output, inputs, "-o"); !s.ok()) return s;
  auto model = ReadModel(o.model);
  if (!model.ok()) return model.status();
  const Model& m = model.value();
  PlyPoints ply;
  ply.position = m.position_m;
  ply.background_rgb = m.background_rgb;
  // The surfel (nx ny nz: the names MeshLab, CloudCompare, Open3D and 3DGS files read; radius:
  // the disc about the point that covers the surfel's rectangle, metres) and the linear
  // background colour.
  ply.float_names = {"nx", "ny", "nz", "radius", "bg_r", "bg_g", "bg_b"};
  constexpr size_t kCommon = 7;
  const auto extra = m.appearance->PlyFloatNames();
  ply.float_names.insert(ply.float_names.end(), extra.begin(), extra.end());
  const size_t nf = ply.float_names.size();
  ply.float_values.resize(m.leaf_count() * nf);
  for (size_t i = 0; i < m.leaf_count(); ++i) {
    float* row = ply.float_values.data() + i * nf;
    const Eigen::Vector3f& n = m.surfels.normal(i);
    row[0] = n.x();
    row[1] = n.y();
    row[2] = n.z();
    row[3] = m.surfels.DiscRadius(i);
    row[4] = m.background_rgb[i].x();
    row[5] = m.background_rgb[i].y();
    row[6] = m.background_rgb[i].z();
    m.appearance->PlyFloats(i, row + kCommon);
  }
  ply.comments = {"lumitree model export", "lumitree method " + std::string(MethodName(m.method)),
                  "lumitree voxel_m " + std::to_string(m.voxel_m),
                  "lumitree units: positions in metres (world, Z up); colours linear Rec.709"};
  for (std::string& c : LightComments(*m.appearance)) ply.comments.push_back(std::move(c));
  return WritePly(o.output, ply);
}

}  // namespace lumitree
