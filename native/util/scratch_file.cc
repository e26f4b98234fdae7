#include "util/scratch_file.h"

#include <fcntl.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>
#include <string>
#include <utility>

namespace lumitree {
namespace {

std::string Why() { return std::strerror(errno); }

}  // namespace

Result<ScratchFile> ScratchFile::Create(const std::filesystem::path& folder) {
  std::string name = (folder / ".lumitree-scratch-XXXXXX").string();
  const int fd = mkstemp(name.data());
  if (fd < 0) return Status::Error(folder.string() + ": cannot create a scratch file: " + Why());
  unlink(name.c_str());
  return ScratchFile(fd, folder);
}

ScratchFile::ScratchFile(ScratchFile&& other) noexcept
    : fd_(std::exchange(other.fd_, -1)), folder_(std::move(other.folder_)) {}

ScratchFile& ScratchFile::operator=(ScratchFile&& other) noexcept {
  if (this != &other) {
    if (fd_ >= 0) close(fd_);
    fd_ = std::exchange(other.fd_, -1);
    folder_ = std::move(other.folder_);
  }
  return *this;
}

ScratchFile::~ScratchFile() {
  if (fd_ >= 0) close(fd_);
}

Status ScratchFile::Write(uint64_t offset, const void* data, size_t bytes) const {
  const char* p = static_cast<const char*>(data);
  while (bytes > 0) {
    const ssize_t n = pwrite(fd_, p, bytes, static_cast<off_t>(offset));
    if (n < 0 && errno == EINTR) continue;
    if (n <= 0) return Status::Error(folder_.string() + ": scratch file: write failed: " + Why());
    p += n, offset += n, bytes -= n;
  }
  return Status::Ok();
}

Status ScratchFile::Read(uint64_t offset, void* data, size_t bytes) const {
  char* p = static_cast<char*>(data);
  while (bytes > 0) {
    const ssize_t n = pread(fd_, p, bytes, static_cast<off_t>(offset));
    if (n < 0 && errno == EINTR) continue;
    if (n <= 0) return Status::Error(folder_.string() + ": scratch file: read failed: " + Why());
    p += n, offset += n, bytes -= n;
  }
  return Status::Ok();
}

}  // namespace lumitree
