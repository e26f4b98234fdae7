// A command never writes onto one of its own inputs (native/README.md, "Outputs"): before
// anything is written, each output path is compared with every input, by resolved path and, where
// both exist, by device and inode (a hard link or another spelling of the same file).
#pragma once

#include <filesystem>
#include <span>
#include <string_view>

#include "util/status.h"

namespace lumitree {

// Whether the two paths name the same file or folder (or would, once `a` is created).
bool SameFile(const std::filesystem::path& a, const std::filesystem::path& b);

// Error naming `option` when `output` is one of `inputs`.
Status CheckNotAnInput(const std::filesystem::path& output,
                       std::span<const std::filesystem::path> inputs, std::string_view option);

// Error naming `option` when the folder `output` would be written into does not exist or is not
// writable, so that a long run fails at its start rather than at its end.
Status CheckOutputFolder(const std::filesystem::path& output, std::string_view option);

}  // namespace lumitree
