#include "appearance/model_file.h"

#include <cmath>
#include <cstring>

#include "lightfield/direction_quadtree.h"
#include "util/atomic_file.h"
#include "util/check.h"
#include "util/checksum.h"
#include "util/read_file.h"

namespace lumitree {
namespace {

constexpr char kMagic[8] = {'L', 'U', 'M', 'I', 'T', 'R', 'E', 'E'};

std::string Payload(const Model& m) {
  ByteWriter w;
  w.Put<uint32_t>(static_cast<uint32_t>(m.background_estimator));
  w.Put<uint32_t>(static_cast<uint32_t>(m.quadtree_edge));
  w.Put<double>(m.voxel_m);
  w.Put<uint64_t>(m.sample_count);
  w.Put<uint64_t>(m.raw_bytes);
  w.Put<uint64_t>(m.leaf_count());
  m.terms.Serialize(w);
  for (size_t i = 0; i < m.leaf_count(); ++i) {
    w.PutBytes(m.position_m[i].data(), 3 * sizeof(float));
    w.PutBytes(m.background_rgb[i].data(), 3 * sizeof(float));
  }
  m.surfels.Serialize(w);
  m.appearance->Serialize(w);
  return std::move(w.bytes());
}

}  // namespace

size_t ModelFileBytes(const Model& m) {
  static_assert(kModelFixedBytes ==
                kModelHeaderBytes + 2 * sizeof(uint32_t) + sizeof(double) + 3 * sizeof(uint64_t));
  return kModelFixedBytes + m.terms.PayloadBytes() + m.leaf_count() * kCommonBytesPerLeaf +
         m.surfels.PayloadBytes() + m.appearance->PayloadBytes();
}

Result<std::string> EncodeModel(const std::filesystem::path& path, const Model& model) {
  // Every per-leaf array the payload writes is indexed by the same leaves.
  LUMITREE_CHECK(model.surfels.size() == model.leaf_count());
  LUMITREE_CHECK(model.background_rgb.size() == model.leaf_count());
  LUMITREE_CHECK(model.appearance != nullptr && model.appearance->method() == model.method);
  (void)path;
  const std::string payload = Payload(model);
  ByteWriter w;
  w.PutBytes(kMagic, sizeof(kMagic));
  w.Put<uint32_t>(kModelFormatVersion);
  w.Put<uint32_t>(static_cast<uint32_t>(model.method));
  w.Put<uint64_t>(payload.size());
  w.Put<uint64_t>(Fnv1a64(payload));
  w.bytes() += payload;
  return std::move(w.bytes());
}

Status WriteModel(const std::filesystem::path& path, const Model& model) {
  auto bytes = EncodeModel(path, model);
  if (!bytes.ok()) return bytes.status();
  return WriteFileAtomically(path, bytes.value());
}

Result<Model> ReadModel(const std::filesystem::path& path, FindAppearanceReader find_reader) {
  auto bytes = ReadFileBytes(path, "model");
  if (!bytes.ok()) return bytes.status();
  return DecodeModel(bytes.value(), path.string(), find_reader);
}

namespace {

// The 32-byte header: magic, version, method, payload size and checksum, each checked. Returns
// the payload, and sets the method and the reader of its payload.
Result<std::string_view> ReadHeader(std::string_view bytes, const std::string& name,
                                    FindAppearanceReader find_reader, Method* method_out,
                                    AppearanceReader* reader_out) {
  ByteReader r(bytes);
  char magic[8];
  uint32_t version = 0, method = 0;
  uint64_t size = 0, checksum = 0;
  const bool read = r.GetBytes(magic, 8);
  if (!read || std::memcmp(magic, kMagic, 8) != 0) {
    if (read && std::memcmp(magic, "LUMIPART", 8) == 0) {  // appearance/model_parts.h
      return Status::Error(name +
                           ": one part of a partitioned reconstruction, not a model "
                           "(bad magic); put the parts together with lumitree join");
    }
    return Status::Error(name + ": not a lumitree model (bad magic)");
  }
  if (!r.Get(&version) || version != kModelFormatVersion) {
    return Status::Error(name + ": model format version " + std::to_string(version) +
                         " is not supported (this build reads " +
                         std::to_string(kModelFormatVersion) + ")");
  }
  if (!r.Get(&method) || !r.Get(&size) || !r.Get(&checksum)) {
    return Status::Error(name + ": truncated header");
  }
  if (size != r.remaining()) {
    return Status::Error(name + ": payload is " + std::to_string(r.remaining()) +
                         " bytes, header says " + std::to_string(size) + " (truncated?)");
  }
  const std::string_view payload(bytes.data() + kModelHeaderBytes, size);
  if (Fnv1a64(payload) != checksum) return Status::Error(name + ": checksum mismatch (corrupt)");
  *method_out = static_cast<Method>(method);
  *reader_out = find_reader(*method_out);
  if (!*reader_out)
    return Status::Error(name + ": method: unknown value " + std::to_string(method));
  return payload;
}

// The payload's fixed fields (estimator, quadtree edge, voxel, counts), each checked; returns
// the leaf count.
Result<uint64_t> ReadFixedFields(ByteReader& p, const std::string& name, Model* m) {
  uint32_t estimator = 0, edge = 0;
  uint64_t leaves = 0;
  if (!p.Get(&estimator) || !p.Get(&edge) || !p.Get(&m->voxel_m) || !p.Get(&m->sample_count) ||
      !p.Get(&m->raw_bytes) || !p.Get(&leaves)) {
    return Status::Error(name + ": truncated payload");
  }
  if (!(std::isfinite(m->voxel_m) && m->voxel_m > 0.0 && m->voxel_m < 1e6)) {
    return Status::Error(name + ": voxel_m: expected a size in (0, 1e6) m");
  }
  if (estimator > static_cast<uint32_t>(BackgroundEstimator::kMedianMad)) {
    return Status::Error(name + ": background_estimator: unknown value " +
                         std::to_string(estimator));
  }
  if (edge > uint32_t(DirectionQuadtree::kMaxEdge) || !IsPowerOfTwo(int(edge))) {
    return Status::Error(name + ": quadtree_edge: expected a power of two in [2, " +
                         std::to_string(DirectionQuadtree::kMaxEdge) + "] (got " +
                         std::to_string(edge) + ")");
  }
  m->background_estimator = static_cast<BackgroundEstimator>(estimator);
  m->quadtree_edge = static_cast<int>(edge);
  return leaves;
}

// Every leaf's position and background colour, finite.
Status ReadLeaves(ByteReader& p, uint64_t leaves, const std::string& name, Model* m) {
  if (!p.Holds(leaves, kCommonBytesPerLeaf)) return Status::Error(name + ": truncated leaves");
  m->position_m.resize(leaves);
  m->background_rgb.resize(leaves);
  for (uint64_t i = 0; i < leaves; ++i) {
    if (!p.GetBytes(m->position_m[i].data(), 3 * sizeof(float)) ||
        !p.GetBytes(m->background_rgb[i].data(), 3 * sizeof(float))) {
      return Status::Error(name + ": truncated leaves");
    }
    if (!m->position_m[i].allFinite() || !m->background_rgb[i].allFinite()) {
      return Status::Error(name + ": leaf " + std::to_string(i) + ": non-finite value");
    }
  }
  return Status::Ok();
}

}  // namespace

Result<Model> DecodeModel(std::string_view bytes, const std::string& name,
                          FindAppearanceReader find_reader) {
  Model m;
  AppearanceReader read_appearance = nullptr;
  auto payload = ReadHeader(bytes, name, find_reader, &m.method, &read_appearance);
  if (!payload.ok()) return payload.status();
  ByteReader p(payload.value());
  auto leaves = ReadFixedFields(p, name, &m);
  if (!leaves.ok()) return leaves.status();
  auto terms = ReconstructionTerms::Deserialize(p);
  if (!terms.ok()) return Status::Error(name + ": " + terms.message());
  m.terms = std::move(terms.value());
  if (Status s = ReadLeaves(p, leaves.value(), name, &m); !s.ok()) return s;
  auto surfels = Surfels::Deserialize(p, leaves.value(), m.voxel_m);
  if (!surfels.ok()) return Status::Error(name + ": " + surfels.message());
  m.surfels = std::move(surfels.value());
  auto appearance = read_appearance(p, leaves.value());
  if (!appearance.ok()) return Status::Error(name + ": " + appearance.message());
  if (p.remaining() != 0) return Status::Error(name + ": trailing bytes after the payload");
  m.appearance = std::move(appearance.value());
  m.appearance->AttachPositions(m.position_m, m.voxel_m);
  return m;
}

}  // namespace lumitree
