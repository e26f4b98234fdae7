#include "util/atomic_file.h"

#include <unistd.h>

#include <atomic>
#include <cerrno>
#include <cstring>
#include <fstream>

namespace lumitree {
namespace {
std::atomic<unsigned> g_counter{0};
}

AtomicFile::AtomicFile(std::filesystem::path target) : target_(std::move(target)) {
  // Keep the extension last: some writers (OpenImageIO) pick the format from it.
  std::string name = ".";
  name += target_.stem().string();
  name += ".tmp-" + std::to_string(::getpid()) + "-" + std::to_string(g_counter++);
  name += target_.extension().string();
  temp_ = target_.parent_path() / name;
}

AtomicFile::~AtomicFile() {
  if (!committed_) {
    std::error_code ec;
    std::filesystem::remove(temp_, ec);
  }
}

Status AtomicFile::Commit() {
  std::error_code ec;
  std::filesystem::rename(temp_, target_, ec);
  if (ec) return Status::Error(target_.string() + ": cannot write: " + ec.message());
  committed_ = true;
  return Status::Ok();
}

Status WriteFileAtomically(const std::filesystem::path& target, const std::string& bytes) {
  AtomicFile file(target);
  {
    std::ofstream out(file.temp_path(), std::ios::binary | std::ios::trunc);
    if (!out) {
      return Status::Error(target.string() + ": cannot write: " + std::strerror(errno));
    }
    out.write(bytes.data(), static_cast<std::streamsize>(bytes.size()));
    out.flush();
    if (!out) return Status::Error(target.string() + ": write failed: " + std::strerror(errno));
  }
  return file.Commit();
}

}  // namespace lumitree
