// A temporary file for data that does not fit in memory: created in a folder and unlinked at
// once, so that it disappears when it is closed, however the process ends, and is never mistaken
// for an output.
#pragma once

#include <cstddef>
#include <cstdint>
#include <filesystem>

#include "util/status.h"

namespace lumitree {

class ScratchFile {
 public:
  static Result<ScratchFile> Create(const std::filesystem::path& folder);
  ScratchFile(ScratchFile&& other) noexcept;
  ScratchFile& operator=(ScratchFile&& other) noexcept;
  ScratchFile(const ScratchFile&) = delete;
  ~ScratchFile();

  Status Write(uint64_t offset, const void* data, size_t bytes) const;
  Status Read(uint64_t offset, void* data, size_t bytes) const;

 private:
  ScratchFile(int fd, std::filesystem::path folder) : fd_(fd), folder_(std::move(folder)) {}
  int fd_ = -1;
  std::filesystem::path folder_;  // for messages
};

}  // namespace lumitree
