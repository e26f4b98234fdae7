#include "util/output_guard.h"

#include <sys/stat.h>
#include <unistd.h>

#include <string>

namespace lumitree {

namespace {

// The file's device and inode, following symbolic links as std::filesystem::equivalent does.
bool FileId(const std::filesystem::path& p, uint64_t* device, uint64_t* inode) {
  struct stat st;
  if (::stat(p.c_str(), &st) != 0) return false;
  *device = static_cast<uint64_t>(st.st_dev);
  *inode = static_cast<uint64_t>(st.st_ino);
  return true;
}

}  // namespace

InputFiles::InputFiles(std::span<const std::filesystem::path> inputs) {
  for (const std::filesystem::path& p : inputs) {
    Input in;
    in.path = p;
    in.exists = FileId(p, &in.device, &in.inode);
    std::error_code ec;
    in.canonical = std::filesystem::weakly_canonical(p, ec);
    in.resolved = !ec;
    inputs_.push_back(std::move(in));
  }
}

// SameFile(output, input) for every input at once: where both exist they are the same file when
// device and inode agree; otherwise when their resolved paths do.
const std::filesystem::path* InputFiles::Find(const std::filesystem::path& output) const {
  uint64_t device = 0, inode = 0;
  const bool exists = FileId(output, &device, &inode);
  std::error_code ec;
  const std::filesystem::path canonical = std::filesystem::weakly_canonical(output, ec);
  const bool resolved = !ec;
  for (const Input& in : inputs_) {
    if (exists && in.exists) {
      if (device == in.device && inode == in.inode) return &in.path;
    } else if (resolved && in.resolved && canonical == in.canonical) {
      return &in.path;
    }
  }
  return nullptr;
}

bool SameFile(const std::filesystem::path& a, const std::filesystem::path& b) {
  const std::filesystem::path inputs[] = {b};
  return InputFiles(inputs).Find(a) != nullptr;
}

Status CheckNotAnInput(const std::filesystem::path& output, const InputFiles& inputs,
                       std::string_view option) {
  if (const std::filesystem::path* in = inputs.Find(output)) {
    return Status::Error(std::string(option) + " " + output.string() +
                         ": is an input of this command (" + in->string() +
                         "); choose another output");
  }
  return Status::Ok();
}

Status CheckNotAnInput(const std::filesystem::path& output,
                       std::span<const std::filesystem::path> inputs, std::string_view option) {
  return CheckNotAnInput(output, InputFiles(inputs), option);
}

Status CheckOutputFolder(const std::filesystem::path& output, std::string_view option) {
  const std::filesystem::path folder = output.has_parent_path() ? output.parent_path() : ".";
  std::error_code ec;
  const std::string where = std::string(option) + " " + output.string() + ": ";
  if (std::filesystem::is_directory(output, ec)) return Status::Error(where + "is a folder");
  if (!std::filesystem::is_directory(folder, ec)) {
    return Status::Error(where + "folder " + folder.string() + " does not exist");
  }
  if (::access(folder.c_str(), W_OK) != 0) {
    return Status::Error(where + "folder " + folder.string() + " is not writable");
  }
  return Status::Ok();
}

}  // namespace lumitree
