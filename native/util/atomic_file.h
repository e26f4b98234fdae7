// Outputs appear complete or not at all: write to a temporary file beside the target, then rename
// (atomic on POSIX within a filesystem). A writer that is destroyed without Commit() removes its
// temporary file, so a failure never leaves a half-written model that looks finished.
#pragma once

#include <filesystem>
#include <string>

#include "util/status.h"

namespace lumitree {

class AtomicFile {
 public:
  explicit AtomicFile(std::filesystem::path target);
  ~AtomicFile();
  AtomicFile(const AtomicFile&) = delete;
  AtomicFile& operator=(const AtomicFile&) = delete;

  // Where to write the content; unique per process and target.
  const std::filesystem::path& temp_path() const { return temp_; }
  const std::filesystem::path& target() const { return target_; }
  // Renames the temporary file onto the target. Fails if it is missing or the rename fails.
  Status Commit();

 private:
  std::filesystem::path target_;
  std::filesystem::path temp_;
  bool committed_ = false;
};

// Writes `bytes` to `target` atomically.
Status WriteFileAtomically(const std::filesystem::path& target, const std::string& bytes);

}  // namespace lumitree
