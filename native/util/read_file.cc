#include "util/read_file.h"

#include <fstream>
#include <sstream>

namespace lumitree {

Result<std::string> ReadFileBytes(const std::filesystem::path& path, std::string_view what) {
  const std::string name = path.string();
  std::error_code ec;
  if (std::filesystem::is_directory(path, ec)) return Status::Error(name + ": is a directory");
  std::ifstream in(path, std::ios::binary);
  if (!in) {
    return Status::Error(name + ": cannot open" + (what.empty() ? "" : " " + std::string(what)) +
                         " (missing file?)");
  }
  std::ostringstream bytes;
  bytes << in.rdbuf();
  if (in.bad()) return Status::Error(name + ": cannot read");
  return bytes.str();
}

}  // namespace lumitree
