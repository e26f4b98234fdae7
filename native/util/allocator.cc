#include "util/allocator.h"

#include <malloc.h>
#include <unistd.h>

#include <cstdlib>
#include <string>

namespace lumitree {
namespace {

// glibc has no getters for these; they are what the functions below last set (glibc's own
// defaults, 128 KiB each, until one of them runs).
struct Trimming {
  int threshold_bytes = 128 * 1024;
  int top_pad_bytes = 128 * 1024;
};
Trimming trimming;

void SetTrimming(const Trimming& t) {
  trimming = t;
  mallopt(M_TRIM_THRESHOLD, t.threshold_bytes);
  mallopt(M_TOP_PAD, t.top_pad_bytes);
}

}  // namespace

void TuneAllocatorForLargeBuffers() {
  // The largest mmap threshold glibc accepts on 64-bit (4 Mi * sizeof(long)): blocks below it come
  // from the heap and are reused after free.
  mallopt(M_MMAP_THRESHOLD, 32 * 1024 * 1024);
  // Keep up to 1 GiB of freed memory at the heap top instead of returning it to the kernel, and
  // grow the heap in 256 MiB steps, so growth is rare.
  SetTrimming({.threshold_bytes = 1024 * 1024 * 1024, .top_pad_bytes = 256 * 1024 * 1024});
}

void RestartWithHugePages(char** argv) {
  constexpr const char* kTunable = "glibc.malloc.hugetlb";
  const char* tunables = std::getenv("GLIBC_TUNABLES");
  std::string value = tunables ? tunables : "";
  if (value.find(kTunable) != std::string::npos) return;  // set already, by us or the user
  value += (value.empty() ? "" : ":") + std::string(kTunable) + "=1";
  if (setenv("GLIBC_TUNABLES", value.c_str(), 1) != 0) return;
  execv("/proc/self/exe", argv);
  // Not re-executed (no /proc, for one): go on with small pages.
}

void ReturnFreedMemory() {
  // Buffers of a megabyte or more get their own mappings again, and go back whole when freed:
  // a bucket's buffers would otherwise leave holes in the heap that the budget still counts.
  mallopt(M_MMAP_THRESHOLD, 1024 * 1024);
  SetTrimming({.threshold_bytes = 8 * 1024 * 1024, .top_pad_bytes = 8 * 1024 * 1024});
  malloc_trim(0);
}

ScopedFreedMemoryReturn::ScopedFreedMemoryReturn()
    : kept_threshold_bytes_(trimming.threshold_bytes), kept_top_pad_bytes_(trimming.top_pad_bytes) {
  // A free that leaves a heap's top chunk above the threshold shrinks that heap (the main one and
  // each thread's) to the pad: so the last buffer freed on top of the others returns them all.
  SetTrimming({.threshold_bytes = 1024 * 1024, .top_pad_bytes = 128 * 1024});
}

ScopedFreedMemoryReturn::~ScopedFreedMemoryReturn() {
  SetTrimming({.threshold_bytes = kept_threshold_bytes_, .top_pad_bytes = kept_top_pad_bytes_});
}

}  // namespace lumitree
