#include "util/output_guard.h"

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

}  // namespace lumitree
