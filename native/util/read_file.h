// A whole file's bytes, or the one-line error that names it: a directory, a file that cannot be
// opened ("cannot open WHAT (missing file?)"), or one that cannot be read.
#pragma once

#include <filesystem>
#include <string>
#include <string_view>

#include "util/status.h"

namespace lumitree {

Result<std::string> ReadFileBytes(const std::filesystem::path& path, std::string_view what = {});

}  // namespace lumitree
