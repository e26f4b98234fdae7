#include "util/output_guard.h"

#include <unistd.h>

#include <string>

namespace lumitree {

bool SameFile(const std::filesystem::path& a, const std::filesystem::path& b) {
  std::error_code ec;
  if (std::filesystem::exists(a, ec) && std::filesystem::exists(b, ec)) {
    const bool same = std::filesystem::equivalent(a, b, ec);
    if (!ec) return same;
  }
  const auto ca = std::filesystem::weakly_canonical(a, ec);
  if (ec) return false;
  const auto cb = std::filesystem::weakly_canonical(b, ec);
  return !ec && ca == cb;
}

Status CheckNotAnInput(const std::filesystem::path& output,
                       std::span<const std::filesystem::path> inputs, std::string_view option) {
  for (const auto& in : inputs) {
    if (SameFile(output, in)) {
      return Status::Error(std::string(option) + " " + output.string() +
                           ": is an input of this command (" + in.string() +
                           "); choose another output");
    }
  }
  return Status::Ok();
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
