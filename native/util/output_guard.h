// A command never writes onto one of its own inputs (native/README.md, "Outputs"): before
// anything is written, each output path is compared with every input, by resolved path and, where
// both exist, by device and inode (a hard link or another spelling of the same file).
#pragma once

#include <cstdint>
#include <filesystem>
#include <span>
#include <string_view>
#include <vector>

#include "util/status.h"

namespace lumitree {

// Whether the two paths name the same file or folder (or would, once `a` is created).
bool SameFile(const std::filesystem::path& a, const std::filesystem::path& b);

// A command's inputs, each resolved once (device and inode where it exists, and its resolved
// path), so that each output costs one stat and one path resolution however many inputs there
// are: a render checks two outputs a view against every file of its dataset.
class InputFiles {
 public:
  explicit InputFiles(std::span<const std::filesystem::path> inputs);
  // The input that `output` names, or null: where both exist, the one with its device and inode;
  // otherwise the one with its resolved path.
  const std::filesystem::path* Find(const std::filesystem::path& output) const;

 private:
  struct Input {
    std::filesystem::path path;
    bool exists = false;
    uint64_t device = 0, inode = 0;
    bool resolved = false;  // weakly_canonical succeeded
    std::filesystem::path canonical;
  };
  std::vector<Input> inputs_;
};

// Error naming `option` when `output` is one of `inputs`.
Status CheckNotAnInput(const std::filesystem::path& output, const InputFiles& inputs,
                       std::string_view option);
Status CheckNotAnInput(const std::filesystem::path& output,
                       std::span<const std::filesystem::path> inputs, std::string_view option);

// Error naming `option` when the folder `output` would be written into does not exist or is not
// writable, so that a long run fails at its start rather than at its end.
Status CheckOutputFolder(const std::filesystem::path& output, std::string_view option);

}  // namespace lumitree
