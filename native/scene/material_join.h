// Materials joined by their highlights (native/README.md, "Stages"). ClusterMaterials
// (scene/materials.h) groups leaves by diffuse colour, so a glossy object with a texture comes
// out as one material per colour of the texture, each with a lobe of its own. Specular
// materials whose leaves touch and whose fitted lobes agree (one shape, exponents and specular
// colours within a ratio) are candidates to be one material: one lobe over a per-leaf diffuse
// colour, which each leaf's background already is. Whether a candidate group is joined is the
// held-out views' call (scene/global_fit_stages.h, JoinMaterialsByLobes).
#pragma once

#include <span>
#include <vector>

#include "appearance/global_appearance.h"
#include "lightfield/octree.h"

namespace lumitree {

struct MaterialJoinOptions {
  // Lobes agree within these: the larger exponent over the smaller, the brighter specular colour
  // over the dimmer (their channel means), and the L1 distance of their chromaticities.
  // See native/README.md, "Stages", for the lobes of one object's colours and of different
  // objects that they were set between.
  double max_exponent_ratio = 1.5;
  double max_specular_ratio = 1.5;
  double max_specular_chroma_l1 = 0.1;
  // Two materials touch where at least this many of their leaves are 26-neighbours of the
  // other's: a few stray leaves at a contact are no shared surface.
  size_t min_touching_leaves = 10;
  // The held-out views' cost of a joined material may be at most this share above the sum of its
  // parts' (the joined lobe has fewer parameters to fit the same samples).
  double max_held_out_rise = 0.01;
};

// Whether two specular materials' lobes agree.
bool LobesAgree(const SceneMaterial& a, const SceneMaterial& b, const MaterialJoinOptions& o);

// The groups of two or more specular materials that touch and agree, each chained by such pairs
// (union-find), each in increasing order of material, the groups in order of their first.
std::vector<std::vector<size_t>> MaterialsToJoin(const Octree& octree,
                                                 std::span<const uint16_t> leaf_material,
                                                 std::span<const SceneMaterial> materials,
                                                 const MaterialJoinOptions& o);

}  // namespace lumitree
