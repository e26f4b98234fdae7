// Model files read with the method registry's readers: what every command that opens a model
// calls (the format is appearance/model_file.h).
#pragma once

#include <filesystem>
#include <string>
#include <string_view>

#include "appearance/model.h"
#include "appearance/model_parts.h"

namespace lumitree {

// Fails on a missing file, a wrong magic or version, a method this build does not know,
// truncation, a checksum mismatch or non-finite values, naming the file.
Result<Model> ReadModel(const std::filesystem::path& path);
// The same from the file's bytes; `name` is the file named in messages.
Result<Model> DecodeModel(std::string_view bytes, const std::string& name);
// A part of a partitioned reconstruction (appearance/model_parts.h), from its file's bytes.
Result<ModelPart> DecodeModelPart(std::string_view bytes, const std::string& name);

}  // namespace lumitree
