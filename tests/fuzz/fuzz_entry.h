// The entry point every fuzz target shares. main turns std::bad_alloc into one error line (a
// decoder may size a buffer from a hostile header), so here it is a refused input; any other
// exception escapes and is a finding.
#pragma once

#include <cstddef>
#include <cstdint>
#include <new>

namespace lumitree::fuzz {

inline int RunRefusingBadAlloc(void (*target)(const uint8_t*, size_t), const uint8_t* data,
                               size_t size) {
  try {
    target(data, size);
  } catch (const std::bad_alloc&) {
  }
  return 0;
}

}  // namespace lumitree::fuzz
