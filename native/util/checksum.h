#pragma once

#include <cstddef>
#include <cstdint>
#include <string_view>

namespace lumitree {

// FNV-1a, 64 bit: detects truncation and corruption of model files (not an adversary).
uint64_t Fnv1a64(std::string_view bytes);

}  // namespace lumitree
