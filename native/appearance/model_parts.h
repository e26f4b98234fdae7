// A model put together from the parts of a partitioned reconstruction (native/README.md,
// "Parts"). Each part fits the leaves of a run of coarse cells, and its file holds those leaves as
// a model of their own behind a part header, so that nothing reads a part as a whole model:
//
//   offset  size  field
//   0       8     magic "LUMIPART"
//   8       4     u32 part format version (kPartFormatVersion)
//   12      4     u32 part index, from 0
//   16      4     u32 part count
//   20      4     u32 0
//   24      8     u64 FNV-1a 64 of the partition file's bytes
//   32      8     u64 direction-quadtree elements of the part's leaves (the raw model's size)
//   40      ...   the part's leaves as a model file (appearance/model_file.h)
#pragma once

#include <string>
#include <string_view>
#include <vector>

#include "appearance/model_file.h"

namespace lumitree {

inline constexpr uint32_t kPartFormatVersion = 1;

struct ModelPart {
  uint32_t index = 0, count = 0;
  uint64_t partition_hash = 0;
  uint64_t quadtree_elements = 0;
  Model model;
};

// Leaves [begin, end) of `model`, as a model of their own of `samples` samples; fails for a
// method that cannot be put together from parts (Appearance::NewEmpty).
Result<Model> CutModel(const Model& model, size_t begin, size_t end, uint64_t samples);
// The models of consecutive parts in order, as the one model of all their leaves; they must
// agree on the method, its settings and the terms. `quadtree_elements` over all parts sizes the
// raw model.
Result<Model> JoinModels(std::vector<ModelPart>& parts, uint64_t quadtree_elements);

// The file size of the raw model of `leaves` leaves holding `elements` quadtree elements, before
// any colour term: what `info` compares a model with.
uint64_t RawModelBytes(const ReconstructionTerms& terms, uint64_t leaves, uint64_t elements);

Result<std::string> EncodeModelPart(const std::filesystem::path& path, const ModelPart& part);
// Fails on a wrong magic or version, or on what DecodeModel refuses, naming the file.
Result<ModelPart> DecodeModelPart(std::string_view bytes, const std::string& name,
                                  FindAppearanceReader find_reader);

}  // namespace lumitree
