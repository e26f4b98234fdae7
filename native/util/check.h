// Invariant checks, after pbrt-v4's CHECK and DCHECK. A broken invariant is a bug in lumitree,
// never bad input: input is validated where it is read, with an error naming the file and the
// field (native/README.md, "Inputs"). A failed check throws InternalError, which `main` turns
// into one "lumitree: error: internal: ..." line and exit status 1, from any thread
// (util/parallel.h carries a worker's exception to its caller).
//   LUMITREE_CHECK(cond)   always on: stage boundaries, sizes that the next stage indexes by.
//   LUMITREE_DCHECK(cond)  hot loops: on in builds without NDEBUG and in the sanitizer tier
//                          (tools/test --sanitize defines LUMITREE_DCHECKS), off in Release.
#pragma once

#include <stdexcept>
#include <string>

namespace lumitree {

class InternalError : public std::logic_error {
 public:
  using std::logic_error::logic_error;
};

[[noreturn]] inline void CheckFailed(const char* condition, const char* file, int line) {
  throw InternalError(std::string("check failed: ") + condition + " (" + file + ":" +
                      std::to_string(line) + ")");
}

}  // namespace lumitree

#define LUMITREE_CHECK(cond) \
  ((cond) ? static_cast<void>(0) : ::lumitree::CheckFailed(#cond, __FILE__, __LINE__))

#if !defined(NDEBUG) || defined(LUMITREE_DCHECKS)
#define LUMITREE_DCHECK(cond) LUMITREE_CHECK(cond)
#else
#define LUMITREE_DCHECK(cond) static_cast<void>(0)
#endif
