// Invariant checks (util/check.h) and exceptions out of worker threads (util/parallel.h).
#include "util/check.h"

#include <gtest/gtest.h>

#include <atomic>
#include <new>

#include "util/parallel.h"

namespace lumitree {
namespace {

TEST(Check, AFailedCheckThrowsNamingTheConditionAndWhere) {
  const int leaves = 3;
  EXPECT_NO_THROW(LUMITREE_CHECK(leaves == 3));
  try {
    LUMITREE_CHECK(leaves == 4);
    FAIL() << "no throw";
  } catch (const InternalError& e) {
    const std::string what = e.what();
    EXPECT_NE(what.find("check failed: leaves == 4"), std::string::npos) << what;
    EXPECT_NE(what.find("check_test.cc:"), std::string::npos) << what;
  }
}

// A worker's exception reaches the caller once every worker has ended, instead of
// std::terminate; the other workers still finish their ranges.
TEST(ParallelRanges, AWorkersExceptionIsRethrownToTheCaller) {
  std::atomic<size_t> done{0};
  EXPECT_THROW(ParallelRanges(1000, 4,
                              [&](size_t begin, size_t end, int worker) {
                                if (worker == 2) throw std::bad_alloc();
                                done += end - begin;
                              }),
               std::bad_alloc);
  EXPECT_EQ(done.load(), 750u);
  EXPECT_THROW(ParallelFor(10, 3, [](size_t i) { LUMITREE_CHECK(i != 7); }), InternalError);
}

}  // namespace
}  // namespace lumitree
