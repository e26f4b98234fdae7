#include "util/allocator.h"

#include <malloc.h>

namespace lumitree {

void TuneAllocatorForLargeBuffers() {
  // The largest mmap threshold glibc accepts on 64-bit (4 Mi * sizeof(long)): blocks below it come
  // from the heap and are reused after free.
  mallopt(M_MMAP_THRESHOLD, 32 * 1024 * 1024);
  // Keep up to 1 GiB of freed memory at the heap top instead of returning it to the kernel.
  mallopt(M_TRIM_THRESHOLD, 1024 * 1024 * 1024);
  // Grow the heap in 256 MiB steps, so growth is rare.
  mallopt(M_TOP_PAD, 256 * 1024 * 1024);
}

void ReturnFreedMemory() {
  // Buffers of a megabyte or more get their own mappings again, and go back whole when freed:
  // a bucket's buffers would otherwise leave holes in the heap that the budget still counts.
  mallopt(M_MMAP_THRESHOLD, 1024 * 1024);
  mallopt(M_TRIM_THRESHOLD, 8 * 1024 * 1024);
  mallopt(M_TOP_PAD, 8 * 1024 * 1024);
  malloc_trim(0);
}

}  // namespace lumitree
