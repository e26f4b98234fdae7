#include "appearance/model_parts.h"

#include <cstring>
#include <nlohmann/json.hpp>

#include "appearance/raw_appearance.h"
#include "util/check.h"

namespace lumitree {
namespace {

constexpr char kPartMagic[8] = {'L', 'U', 'M', 'I', 'P', 'A', 'R', 'T'};
constexpr size_t kPartHeaderBytes = 40;

// An empty model with `from`'s header fields and an empty appearance of its kind.
Result<Model> EmptyLike(const Model& from) {
  Model m;
  m.method = from.method;
  m.background_estimator = from.background_estimator;
  m.voxel_m = from.voxel_m;
  m.quadtree_edge = from.quadtree_edge;
  m.terms = from.terms;
  m.surfels = Surfels(from.voxel_m);
  m.appearance = from.appearance->NewEmpty();
  if (!m.appearance) {
    return Status::Error(
        "a scene fit's lights and materials span every part: its model cannot be put together "
        "from parts");
  }
  return m;
}

void AppendLeaves(const Model& from, size_t begin, size_t end, Model* to) {
  to->position_m.insert(to->position_m.end(), from.position_m.begin() + begin,
                        from.position_m.begin() + end);
  to->background_rgb.insert(to->background_rgb.end(), from.background_rgb.begin() + begin,
                            from.background_rgb.begin() + end);
  to->surfels.AppendLeaves(from.surfels, begin, end);
  to->appearance->AppendLeaves(*from.appearance, begin, end);
}

// What every part must share with the first, or the field that differs.
const char* Disagreement(const Model& a, const Model& b) {
  if (a.method != b.method) return "method";
  if (a.background_estimator != b.background_estimator) return "background estimator";
  if (a.voxel_m != b.voxel_m) return "voxel";
  if (a.quadtree_edge != b.quadtree_edge) return "quadtree edge";
  if (a.terms.ToJson() != b.terms.ToJson()) return "terms";
  return nullptr;
}

}  // namespace

uint64_t RawModelBytes(const ReconstructionTerms& terms, uint64_t leaves, uint64_t elements) {
  return kModelFixedBytes + terms.PayloadBytes() + leaves * kCommonBytesPerLeaf +
         leaves * Surfels::kBytesPerLeaf + (leaves + 7) / 8 +
         RawAppearance::PayloadBytesFor(leaves, elements);
}

Result<Model> CutModel(const Model& model, size_t begin, size_t end, uint64_t samples) {
  LUMITREE_CHECK(begin <= end && end <= model.leaf_count());
  auto cut = EmptyLike(model);
  if (!cut.ok()) return cut.status();
  AppendLeaves(model, begin, end, &cut.value());
  cut->sample_count = samples;
  cut->appearance->AttachPositions(cut->position_m, cut->voxel_m);
  return cut;
}

Result<Model> JoinModels(std::vector<ModelPart>& parts, uint64_t quadtree_elements) {
  LUMITREE_CHECK(!parts.empty());
  auto joined = EmptyLike(parts.front().model);
  if (!joined.ok()) return joined.status();
  for (ModelPart& part : parts) {
    if (const char* field = Disagreement(joined.value(), part.model)) {
      return Status::Error("part " + std::to_string(part.index + 1) + ": its " + field +
                           " differs from part " + std::to_string(parts.front().index + 1) + "'s");
    }
    AppendLeaves(part.model, 0, part.model.leaf_count(), &joined.value());
    joined->sample_count += part.model.sample_count;
    part.model = Model();  // each part's memory goes back as soon as it is joined
  }
  joined->raw_bytes = RawModelBytes(joined->terms, joined->leaf_count(), quadtree_elements);
  joined->appearance->AttachPositions(joined->position_m, joined->voxel_m);
  return joined;
}

Result<std::string> EncodeModelPart(const std::filesystem::path& path, const ModelPart& part) {
  auto model = EncodeModel(path, part.model);
  if (!model.ok()) return model.status();
  ByteWriter w;
  w.PutBytes(kPartMagic, sizeof(kPartMagic));
  w.Put<uint32_t>(kPartFormatVersion);
  w.Put<uint32_t>(part.index);
  w.Put<uint32_t>(part.count);
  w.Put<uint32_t>(0);
  w.Put<uint64_t>(part.partition_hash);
  w.Put<uint64_t>(part.quadtree_elements);
  static_assert(sizeof(kPartMagic) + 4 * sizeof(uint32_t) + 2 * sizeof(uint64_t) ==
                kPartHeaderBytes);
  w.bytes() += model.value();
  return std::move(w.bytes());
}

Result<ModelPart> DecodeModelPart(std::string_view bytes, const std::string& name,
                                  FindAppearanceReader find_reader) {
  if (bytes.size() < kPartHeaderBytes || std::memcmp(bytes.data(), kPartMagic, 8) != 0) {
    return Status::Error(name +
                         ": not a part of a partitioned reconstruction (lumitree "
                         "reconstruct --partition ... --part I writes them)");
  }
  ByteReader in(bytes.substr(8, kPartHeaderBytes - 8));
  uint32_t version = 0, zero = 1;
  ModelPart part;
  in.Get(&version);
  in.Get(&part.index);
  in.Get(&part.count);
  in.Get(&zero);
  in.Get(&part.partition_hash);
  in.Get(&part.quadtree_elements);
  if (version != kPartFormatVersion) {
    return Status::Error(name + ": part format version " + std::to_string(version) + ", expected " +
                         std::to_string(kPartFormatVersion));
  }
  if (zero != 0 || part.count == 0 || part.index >= part.count) {
    return Status::Error(name + ": part index: expected a part I of N with I < N");
  }
  auto model = DecodeModel(bytes.substr(kPartHeaderBytes), name, find_reader);
  if (!model.ok()) return model.status();
  part.model = std::move(model.value());
  return part;
}

}  // namespace lumitree
