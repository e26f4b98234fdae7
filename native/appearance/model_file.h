// The model file (native/README.md, "Model file"). Little-endian, written atomically (temp file +
// rename).
//
//   offset  size  field
//   0       8     magic "LUMITREE"
//   8       4     u32 format version (kModelFormatVersion)
//   12      4     u32 method (appearance/method.h)
//   16      8     u64 payload size in bytes
//   24      8     u64 FNV-1a 64 checksum of the payload
//   32      ...   payload:
//                   u32 background estimator, u32 quadtree edge,
//                   f64 voxel edge (m), u64 sample count, u64 raw-model bytes, u64 leaf count,
//                   terms (appearance/model_terms.h): u32 flags (1 effects declared, 2 shadow
//                   rays, 4 clip level set), f64 clip level (0 when unset), u32 note count,
//                   per note u32 bytes and the note in UTF-8,
//                   leaf count x (f32 x, y, z position (m, world); f32 r, g, b background, linear)
//                   leaf count x surfel (i16 x 2 octahedral normal; u8 turn of the rectangle in
//                   1/256 of 90 degrees; i8 u_min, u_max, v_min, v_max
//                   in voxel / 32), ceil(leaf count / 8) bytes of colour-term bits (leaf i: byte
//                   i / 8, bit i % 8), then per set bit 6 x f16 colour term (r, g, b per voxel
//                   along u, then along v); appearance/surfels.h
//                   then the method's own payload (Appearance::Serialize), e.g. for raw:
//                   i32 quadtree edge, leaf count x u32 element count,
//                   elements x (u16 x, u16 y, f32 r, g, b)
#pragma once

#include <filesystem>

#include "appearance/model.h"

namespace lumitree {

// 2: auto models store the global appearance (appearance/global_appearance.h); global added.
// 3: lights have a size; 4: surfels; 5: the reconstruction's terms.
inline constexpr uint32_t kModelFormatVersion = 5;
inline constexpr size_t kModelHeaderBytes = 32;

// The file's size for this model, without writing it.
size_t ModelFileBytes(const Model& model);

Status WriteModel(const std::filesystem::path& path, const Model& model);
// The file's bytes, for a caller that commits the model together with other outputs; `path`
// names the file in messages.
Result<std::string> EncodeModel(const std::filesystem::path& path, const Model& model);
// Reads a method's own payload (Appearance::Serialize) for `leaf_count` leaves; fails on
// truncation or bad values.
using AppearanceReader = Result<std::unique_ptr<Appearance>> (*)(ByteReader& in, size_t leaf_count);
// The reader of a stored method id, or null for an id this build does not know. The method
// registry (methods/registry.h) is the one implementation; this layer sits below it.
using FindAppearanceReader = AppearanceReader (*)(Method method);

// Fails on a missing file, a wrong magic or version, an unknown method, truncation, a checksum
// mismatch or non-finite values, naming the file. methods/model_reader.h reads with the registry.
Result<Model> ReadModel(const std::filesystem::path& path, FindAppearanceReader find_reader);
// The same from the file's bytes; `name` is the file named in messages.
Result<Model> DecodeModel(std::string_view bytes, const std::string& name,
                          FindAppearanceReader find_reader);

}  // namespace lumitree
