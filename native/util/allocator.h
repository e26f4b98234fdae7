// glibc malloc tuning for a process that allocates and frees buffers of megabytes per view.
//
// By default glibc serves each such buffer with a fresh mmap and returns it on free, and trims the
// heap top eagerly, so every view's buffers are page-faulted in again. On the 2-core VMs this
// project runs on, those faults were half of the load + octree time (perf: pvm_irq_enable), and
// keeping the memory for reuse made that stage 2x faster (tools/bench-core). Call once, first
// thing in main(). Peak memory is unchanged; freed memory is simply kept by the process.
#pragma once

namespace lumitree {

void TuneAllocatorForLargeBuffers();

// Transparent huge pages for the heap (native/README.md, "Heap"). glibc backs its heap with
// 2 MiB pages, where the kernel allows them on request, only when its glibc.malloc.hugetlb tunable
// is set, and it reads GLIBC_TUNABLES once, at start-up. So this re-executes the program with
// glibc.malloc.hugetlb=1 added to GLIBC_TUNABLES, unless that variable already sets the tunable
// (to either value; =0 keeps small pages, for example under valgrind). It returns only where it
// did not re-execute. Call first thing in main().
void RestartWithHugePages(char** argv);

// For the rest of a run within a memory budget, once decoding is done (native/README.md,
// "Bounded memory"): freed memory goes back to the kernel again, so that what the budget no
// longer holds stops counting.
void ReturnFreedMemory();

// While one lives, memory freed at the top of any thread's heap goes back to the kernel; then the
// tuning before it holds again. For buffers that worker threads allocated and this thread frees
// for good: glibc gives each thread's heap to that thread's later allocations only, and
// malloc_trim does not shrink those heaps, so without it a decode's last batch buffers stay
// resident, unused, for the rest of the run.
class ScopedFreedMemoryReturn {
 public:
  ScopedFreedMemoryReturn();
  ~ScopedFreedMemoryReturn();
  ScopedFreedMemoryReturn(const ScopedFreedMemoryReturn&) = delete;
  ScopedFreedMemoryReturn& operator=(const ScopedFreedMemoryReturn&) = delete;

 private:
  int kept_threshold_bytes_;
  int kept_top_pad_bytes_;
};

}  // namespace lumitree
