// A part's samples, written by the plan (`dataset partition --part-samples`) so that the part
// reads them instead of decoding every train view (native/README.md, "Parts"). The file is a
// 16-byte header, "LUMISAMP", the format (u32) and the bytes a sample takes (u32), then the
// samples as they are in memory (lightfield/sample.h, little-endian), in view and pixel order:
// the order in which the part's own decode would keep them. The plan records each file's name,
// its sample count (the part's held_samples) and the FNV-1a 64 of its samples' bytes, so a file
// that is cut short, damaged or left by another plan is refused.
#pragma once

#include <filesystem>
#include <functional>
#include <memory>
#include <vector>

#include "lightfield/sample.h"
#include "lightfield/unproject.h"
#include "util/atomic_file.h"

namespace lumitree {

inline constexpr uint32_t kPartSamplesFormat = 1;
inline constexpr size_t kPartSamplesHeaderBytes = 16;

// Writes the N parts' files at once, each appearing whole at Commit or not at all (each is an
// AtomicFile). A sample goes to every part that holds it, halos included.
class PartSamplesWriter {
 public:
  static Result<PartSamplesWriter> Open(const std::vector<std::filesystem::path>& targets);
  PartSamplesWriter(PartSamplesWriter&&) noexcept;
  ~PartSamplesWriter();

  Status Append(size_t part, const LightFieldSample& sample);
  // Writes what is buffered and renames every file onto its target.
  Status Commit();

  uint64_t count(size_t part) const;
  uint64_t fnv1a64(size_t part) const;  // of the samples' bytes, the header not included

 private:
  struct File;
  explicit PartSamplesWriter(std::vector<std::unique_ptr<File>> files);
  std::vector<std::unique_ptr<File>> files_;
};

// Hands the samples of `path` to `sink` a block at a time (as ViewSamples without bounds),
// checking the header, that it holds `count` samples and that their bytes hash to `fnv1a64`.
// `field` names the plan's field that gave the file, for the one-line errors.
Status ReadPartSamples(const std::filesystem::path& path, const std::string& field, uint64_t count,
                       uint64_t fnv1a64, const std::function<Status(const ViewSamples&)>& sink);

}  // namespace lumitree
