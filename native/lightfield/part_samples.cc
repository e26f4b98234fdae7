#include "lightfield/part_samples.h"

#include <cerrno>
#include <cstdio>
#include <cstring>
#include <string_view>

#include "util/checksum.h"

namespace lumitree {
namespace {

constexpr char kMagic[8] = {'L', 'U', 'M', 'I', 'S', 'A', 'M', 'P'};
constexpr uint32_t kSampleBytes = sizeof(LightFieldSample);
// Samples buffered per part before a write, and read per block: 1.75 MiB either way.
constexpr size_t kBlockSamples = size_t{1} << 16;

std::string Why() { return std::strerror(errno); }

std::string Header() {
  std::string h(kMagic, sizeof kMagic);
  const uint32_t words[2] = {kPartSamplesFormat, kSampleBytes};
  h.append(reinterpret_cast<const char*>(words), sizeof words);
  return h;
}

struct FileCloser {
  void operator()(std::FILE* f) const {
    if (f) std::fclose(f);
  }
};
using FilePtr = std::unique_ptr<std::FILE, FileCloser>;

}  // namespace

struct PartSamplesWriter::File {
  explicit File(const std::filesystem::path& target) : atomic(target) {}
  AtomicFile atomic;
  FilePtr out;
  std::vector<LightFieldSample> buffer;
  uint64_t count = 0;
  uint64_t hash = kFnv1a64Basis;

  Status Flush() {
    const std::string_view bytes(reinterpret_cast<const char*>(buffer.data()),
                                 buffer.size() * kSampleBytes);
    hash = Fnv1a64(bytes, hash);
    if (std::fwrite(bytes.data(), 1, bytes.size(), out.get()) != bytes.size()) {
      return Status::Error(atomic.target().string() + ": cannot write: " + Why());
    }
    buffer.clear();
    return Status::Ok();
  }
};

PartSamplesWriter::PartSamplesWriter(std::vector<std::unique_ptr<File>> files)
    : files_(std::move(files)) {}
PartSamplesWriter::PartSamplesWriter(PartSamplesWriter&&) noexcept = default;
PartSamplesWriter::~PartSamplesWriter() = default;

Result<PartSamplesWriter> PartSamplesWriter::Open(
    const std::vector<std::filesystem::path>& targets) {
  std::vector<std::unique_ptr<File>> files;
  const std::string header = Header();
  for (const std::filesystem::path& target : targets) {
    auto file = std::make_unique<File>(target);
    file->out.reset(std::fopen(file->atomic.temp_path().c_str(), "wb"));
    if (!file->out ||
        std::fwrite(header.data(), 1, header.size(), file->out.get()) != header.size()) {
      return Status::Error(target.string() + ": cannot write: " + Why());
    }
    file->buffer.reserve(kBlockSamples);
    files.push_back(std::move(file));
  }
  return PartSamplesWriter(std::move(files));
}

Status PartSamplesWriter::Append(size_t part, const LightFieldSample& sample) {
  File& f = *files_[part];
  f.buffer.push_back(sample);
  ++f.count;
  return f.buffer.size() == kBlockSamples ? f.Flush() : Status::Ok();
}

Status PartSamplesWriter::Commit() {
  for (const std::unique_ptr<File>& f : files_) {
    if (Status s = f->Flush(); !s.ok()) return s;
    if (std::fclose(f->out.release()) != 0) {
      return Status::Error(f->atomic.target().string() + ": cannot write: " + Why());
    }
  }
  for (const std::unique_ptr<File>& f : files_) {
    if (Status s = f->atomic.Commit(); !s.ok()) return s;
  }
  return Status::Ok();
}

uint64_t PartSamplesWriter::count(size_t part) const { return files_[part]->count; }
uint64_t PartSamplesWriter::fnv1a64(size_t part) const { return files_[part]->hash; }

Status ReadPartSamples(const std::filesystem::path& path, const std::string& field, uint64_t count,
                       uint64_t fnv1a64, const std::function<Status(const ViewSamples&)>& sink) {
  const std::string name = path.string();
  const auto refused = [&](const std::string& why) {
    return Status::Error(name + ": " + why + " (" + field +
                         "); plan the partition again with --part-samples");
  };
  FilePtr in(std::fopen(path.c_str(), "rb"));
  if (!in)
    return Status::Error(name + ": cannot open the part's samples (" + field + "): " + Why());
  std::error_code error;
  const uint64_t bytes = std::filesystem::file_size(path, error);
  const uint64_t expected = kPartSamplesHeaderBytes + count * kSampleBytes;
  std::string header(kPartSamplesHeaderBytes, '\0');
  if (error || std::fread(header.data(), 1, header.size(), in.get()) != header.size() ||
      header != Header()) {
    return refused("not a lumitree part's samples of this format");
  }
  if (bytes != expected) {
    return refused(std::to_string(bytes) + " bytes, but its plan's " + std::to_string(count) +
                   " samples take " + std::to_string(expected));
  }
  // Hashed before any sample is handed on: a damaged sample could lie outside the plan's grid.
  const auto each_block = [&](auto&& visit) {
    std::fseek(in.get(), long(kPartSamplesHeaderBytes), SEEK_SET);
    ViewSamples block;
    for (uint64_t first = 0; first < count; first += kBlockSamples) {
      block.sample.resize(std::min<uint64_t>(kBlockSamples, count - first));
      const size_t block_bytes = block.sample.size() * kSampleBytes;
      if (std::fread(block.sample.data(), 1, block_bytes, in.get()) != block_bytes)
        return refused("cannot read: " + Why());
      if (Status s = visit(block, block_bytes); !s.ok()) return s;
    }
    return Status::Ok();
  };
  uint64_t hash = kFnv1a64Basis;
  const Status hashed = each_block([&](const ViewSamples& block, size_t block_bytes) {
    hash = Fnv1a64({reinterpret_cast<const char*>(block.sample.data()), block_bytes}, hash);
    return Status::Ok();
  });
  if (!hashed.ok()) return hashed;
  if (hash != fnv1a64) return refused("its samples do not hash to the plan's samples_fnv1a64");
  return each_block([&](const ViewSamples& block, size_t) { return sink(block); });
}

}  // namespace lumitree
