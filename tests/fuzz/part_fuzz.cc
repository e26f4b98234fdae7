// Fuzz target: the reader of a partitioned reconstruction's part files (appearance/model_parts.h)
// on arbitrary bytes. It must return a part or one error, never throw or crash. A part it accepts
// must write back the very bytes it was read from.
#include <cstdint>
#include <cstdlib>
#include <string_view>

#include "appearance/model_parts.h"
#include "fuzz_entry.h"
#include "methods/model_reader.h"

namespace {

void DecodeAndUse(const uint8_t* data, size_t size) {
  const std::string_view bytes(reinterpret_cast<const char*>(data), size);
  auto part = lumitree::DecodeModelPart(bytes, "fuzz.part");
  if (!part.ok()) return;
  if (part->index >= part->count) std::abort();
  auto again = lumitree::EncodeModelPart("fuzz.part", part.value());
  if (!again.ok() || again.value() != bytes) std::abort();
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  return lumitree::fuzz::RunRefusingBadAlloc(&DecodeAndUse, data, size);
}
