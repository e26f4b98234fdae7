// Outputs appear complete or not at all (native/README.md, "Outputs"): write to a temporary file
// beside the target, then rename (atomic on POSIX within a filesystem).
//  - A writer destroyed without Commit() removes its temporary file.
//  - SIGINT, SIGTERM and SIGHUP remove every live temporary file, then exit with 128 + signal
//    (InstallSignalCleanup).
//  - A process killed outright (SIGKILL, power loss) leaves its temporary files behind; the next
//    AtomicFile in that folder removes those of this machine whose process is gone.
// Temporary names are ".STEM.tmp-HOST-PID-N.EXT", shortened to fit NAME_MAX.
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
  int slot_ = -1;  // in the signal handler's table of live temporary files, or -1
  bool committed_ = false;
};

// Writes `bytes` to the temporary file of `file`, without committing it.
Status WriteBytes(const AtomicFile& file, const std::string& bytes);

// Writes `bytes` to `target` atomically.
Status WriteFileAtomically(const std::filesystem::path& target, const std::string& bytes);

// Installs the handlers that remove live temporary files on SIGINT, SIGTERM and SIGHUP and
// exit with 128 + signal. Call once, early in main.
void InstallSignalCleanup();

// The temporary name AtomicFile uses for `target` (exposed for tests), and whether a file name
// in a folder is one of these temporaries left by a process of this machine that has ended.
std::string TemporaryNameFor(const std::filesystem::path& target, unsigned serial);
bool IsStaleTemporary(const std::string& file_name);

}  // namespace lumitree
