#pragma once

#include <cstddef>
#include <cstdint>
#include <string_view>

namespace lumitree {

// FNV-1a, 64 bit: detects truncation and corruption of model files (not an adversary).
inline constexpr uint64_t kFnv1a64Basis = 0xcbf29ce484222325ull;
uint64_t Fnv1a64(std::string_view bytes);
// The same, going on from `hash` (a file hashed a block at a time, from kFnv1a64Basis).
uint64_t Fnv1a64(std::string_view bytes, uint64_t hash);

}  // namespace lumitree
