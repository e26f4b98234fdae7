// Fuzz target: the partition plan reader (lightfield/partition.h) on arbitrary text. It must
// return a plan or one error, never throw or crash. A plan it accepts must give a grid and the
// cells its first part holds, and read back from its own JSON as the same plan.
#include <cstdint>
#include <cstdlib>
#include <string>
#include <string_view>

#include "fuzz_entry.h"
#include "lightfield/partition.h"

namespace {

void ParseAndUse(const uint8_t* data, size_t size) {
  const std::string_view text(reinterpret_cast<const char*>(data), size);
  auto plan = lumitree::ParsePartition(text, "fuzz.json");
  if (!plan.ok()) return;
  auto grid = plan->Grid();
  if (!grid.ok()) std::abort();  // the reader checked it
  if (plan->CellsHeld(0, grid.value()).size() != size_t{1} << (3 * plan->coarse_levels))
    std::abort();
  const std::string again = lumitree::PartitionJson(plan.value());
  auto reread = lumitree::ParsePartition(again, "again.json");
  if (!reread.ok() || lumitree::PartitionJson(reread.value()) != again) std::abort();
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  return lumitree::fuzz::RunRefusingBadAlloc(&ParseAndUse, data, size);
}
