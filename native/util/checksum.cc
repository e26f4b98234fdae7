#include "util/checksum.h"

namespace lumitree {

uint64_t Fnv1a64(std::string_view bytes) { return Fnv1a64(bytes, kFnv1a64Basis); }

uint64_t Fnv1a64(std::string_view bytes, uint64_t hash) {
  for (unsigned char c : bytes) {
    hash ^= c;
    hash *= 0x100000001b3ull;  // FNV prime
  }
  return hash;
}

}  // namespace lumitree
