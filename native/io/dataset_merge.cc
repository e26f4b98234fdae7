#include "io/dataset_merge.h"

#include <unistd.h>

#include <algorithm>
#include <fstream>
#include <map>
#include <nlohmann/json.hpp>
#include <sstream>
#include <system_error>

#include "io/dataset.h"

namespace lumitree {
namespace {

namespace fs = std::filesystem;
// Ordered, so that the merged transforms.json keeps the capture's key order.
using ojson = nlohmann::ordered_json;

struct Shard {
  fs::path root;
  std::string name;  // ROOT/transforms.json, as messages name it
  ojson doc;
  DatasetShard share;
};

Result<std::string> ReadText(const fs::path& file) {
  std::ifstream in(file, std::ios::binary);
  if (!in) return Status::Error(file.string() + ": cannot open");
  std::ostringstream text;
  text << in.rdbuf();
  if (in.bad()) return Status::Error(file.string() + ": cannot read");
  return text.str();
}

// A dataset that validates (io/dataset.h) and says which share of a capture it holds.
Result<Shard> ReadShard(const fs::path& root) {
  auto ds = LoadDataset(root);
  if (!ds.ok()) return ds.status();
  Shard s{root, (root / "transforms.json").string(), {}, {}};
  if (!ds->shard) {
    return Status::Error(s.name +
                         ": lumitree.shard: missing (not a shard; render-dataset --shard I/N "
                         "writes one)");
  }
  s.share = *ds->shard;
  auto text = ReadText(root / "transforms.json");
  if (!text.ok()) return text.status();
  s.doc = ojson::parse(text.value());  // valid: LoadDataset parsed the same text
  return s;
}

std::string Short(const ojson& v) {
  std::string text = v.dump();
  return text.size() > 60 ? text.substr(0, 57) + "..." : text;
}

// Where two documents first differ: the field's path and the two values there (null where one
// side lacks the field).
struct Difference {
  std::string field;
  const ojson* a = nullptr;
  const ojson* b = nullptr;
};

std::string Join(const std::string& field, const std::string& key) {
  return field.empty() ? key : field + "." + key;
}

// The first field (by path) where `a` and `b` differ; an empty field where they are equal.
Difference FirstDifference(const ojson& a, const ojson& b, const std::string& field) {
  if (a == b) return {};
  if (a.is_object() && b.is_object()) {
    for (const auto& [key, value] : a.items()) {
      if (!b.contains(key)) return {Join(field, key), &value, nullptr};
      if (Difference d = FirstDifference(value, b[key], Join(field, key)); !d.field.empty()) {
        return d;
      }
    }
    for (const auto& [key, value] : b.items()) {
      if (!a.contains(key)) return {Join(field, key), nullptr, &value};
    }
  }
  if (a.is_array() && b.is_array() && a.size() == b.size()) {
    for (size_t i = 0; i < a.size(); ++i) {
      const std::string at = field + "[" + std::to_string(i) + "]";
      if (Difference d = FirstDifference(a[i], b[i], at); !d.field.empty()) return d;
    }
  }
  return {field.empty() ? "<root>" : field, &a, &b};
}

// What must agree across the shards: the document without its frames and per-run blocks.
ojson CaptureDescription(const ojson& doc) {
  ojson d = doc;
  d.erase("frames");
  d["lumitree"].erase("shard");
  d["lumitree"].erase("timing");
  return d;
}

Status CheckSameCapture(const std::vector<Shard>& shards) {
  const ojson first = CaptureDescription(shards[0].doc);
  for (size_t k = 1; k < shards.size(); ++k) {
    const ojson other = CaptureDescription(shards[k].doc);
    const Difference d = FirstDifference(first, other, "");
    if (d.field.empty()) continue;
    return Status::Error(shards[k].name + ": " + d.field + ": " + (d.b ? Short(*d.b) : "missing") +
                         ", but " + shards[0].name + " has " + (d.a ? Short(*d.a) : "none") +
                         " (the shards are not of one capture)");
  }
  return Status::Ok();
}

// Every index 1..N once, all with one N and one number of views.
Status CheckShares(const std::vector<Shard>& shards) {
  const DatasetShard& first = shards[0].share;
  std::map<int, const Shard*> by_index;
  for (const Shard& s : shards) {
    if (s.share.count != first.count || s.share.views != first.views) {
      return Status::Error(s.name + ": lumitree.shard: share " + std::to_string(s.share.index) +
                           "/" + std::to_string(s.share.count) + " of " +
                           std::to_string(s.share.views) + " views, but " + shards[0].name +
                           " is share " + std::to_string(first.index) + "/" +
                           std::to_string(first.count) + " of " + std::to_string(first.views));
    }
    if (auto [it, added] = by_index.emplace(s.share.index, &s); !added) {
      return Status::Error(s.name + ": lumitree.shard.index: share " +
                           std::to_string(s.share.index) + " given twice (also " +
                           it->second->name + ")");
    }
  }
  for (int i = 1; i <= first.count; ++i) {
    if (!by_index.count(i)) {
      return Status::Error("dataset merge: share " + std::to_string(i) + "/" +
                           std::to_string(first.count) + " is missing (" +
                           std::to_string(shards.size()) + " of " + std::to_string(first.count) +
                           " shards given)");
    }
  }
  return Status::Ok();
}

// A view's file, as the loader finds it (io/dataset.h, Dataset::Files).
fs::path ViewFile(const fs::path& root, const std::string& file_path) {
  fs::path p = root / file_path;
  if (!p.has_extension()) p += ".exr";
  return p;
}

struct View {
  const Shard* shard;
  const ojson* frame;
};

// The capture's views by index: each shard holds exactly its share, each view once with its file.
Result<std::vector<View>> CollectViews(const std::vector<Shard>& shards) {
  const int count = shards[0].share.count, total = shards[0].share.views;
  std::vector<View> views(total, View{nullptr, nullptr});
  for (const Shard& s : shards) {
    const ojson& frames = s.doc["frames"];
    for (size_t k = 0; k < frames.size(); ++k) {
      const std::string where = s.name + ": frames[" + std::to_string(k) + "].index";
      const ojson& index = frames[k].contains("index") ? frames[k]["index"] : ojson();
      if (!index.is_number_integer() || index.get<int64_t>() < 0 || index.get<int64_t>() >= total) {
        return Status::Error(where + ": expected a view number in [0, " + std::to_string(total) +
                             ")");
      }
      const int n = index.get<int>();
      if (n % count != s.share.index - 1) {
        return Status::Error(where + ": view " + std::to_string(n) + " belongs to share " +
                             std::to_string(n % count + 1) + "/" + std::to_string(count));
      }
      if (views[n].frame) return Status::Error(where + ": view " + std::to_string(n) + " twice");
      const fs::path file = ViewFile(s.root, frames[k]["file_path"].get<std::string>());
      std::error_code ec;
      if (!fs::is_regular_file(file, ec)) {
        return Status::Error(file.string() + ": missing (frames[" + std::to_string(k) +
                             "].file_path of " + s.name + ")");
      }
      views[n] = {&s, &frames[k]};
    }
  }
  for (int n = 0; n < total; ++n) {
    if (!views[n].frame) {
      const Shard* owner = nullptr;
      for (const Shard& s : shards) owner = s.share.index == n % count + 1 ? &s : owner;
      return Status::Error(owner->name + ": frames: view " + std::to_string(n) +
                           " of its share is missing");
    }
  }
  return views;
}

// lumitree.timing summed over the shards (machine time, not wall time), or none where a shard
// has none.
ojson SummedTiming(const std::vector<Shard>& shards) {
  ojson sum = ojson::object();
  for (const Shard& s : shards) {
    const ojson& lt = s.doc["lumitree"];
    if (!lt.contains("timing") || !lt["timing"].is_object()) return nullptr;
    for (const auto& [key, value] : lt["timing"].items()) {
      if (!value.is_number()) continue;
      sum[key] = (sum.contains(key) ? sum[key].get<double>() : 0.0) + value.get<double>();
    }
  }
  return sum;
}

ojson MergedDocument(const std::vector<Shard>& shards, const std::vector<View>& views) {
  ojson doc = shards[0].doc;
  doc["frames"] = ojson::array();
  for (const View& v : views) doc["frames"].push_back(*v.frame);
  doc["lumitree"].erase("shard");
  const ojson timing = SummedTiming(shards);
  if (timing.is_null()) {
    doc["lumitree"].erase("timing");
  } else {
    doc["lumitree"]["timing"] = timing;
  }
  return doc;
}

// The output may not be a shard (nor hold one); an existing one must be an empty folder, unless
// it is to be replaced.
Status CheckOutput(const MergeShardsOptions& o) {
  std::error_code ec;
  const fs::path out = fs::weakly_canonical(fs::absolute(o.output), ec);
  for (const fs::path& shard : o.shards) {
    const fs::path root = fs::weakly_canonical(fs::absolute(shard), ec);
    const auto [a, b] = std::mismatch(root.begin(), root.end(), out.begin(), out.end());
    if (a == root.end() || b == out.end()) {
      return Status::Error(o.output.string() + ": -o: is, holds or lies in shard " +
                           shard.string());
    }
  }
  if (!fs::exists(o.output, ec)) return Status::Ok();
  if (!fs::is_directory(o.output, ec)) {
    return Status::Error(o.output.string() + ": exists and is not a folder");
  }
  if (!fs::is_empty(o.output, ec) && !o.overwrite) {
    return Status::Error(o.output.string() + ": folder exists and is not empty (use --overwrite)");
  }
  return Status::Ok();
}

// A hidden folder beside the output, removed unless Publish renames it into place.
class PartialFolder {
 public:
  explicit PartialFolder(const fs::path& output)
      : output_(fs::absolute(output).lexically_normal()) {
    if (output_.filename().empty()) output_ = output_.parent_path();  // "out/"
    std::string name = ".";
    name += output_.filename().string();
    name += ".partial-";
    name += std::to_string(getpid());
    path_ = output_.parent_path() / name;
  }
  ~PartialFolder() {
    std::error_code ec;
    if (!published_) fs::remove_all(path_, ec);
  }
  const fs::path& path() const { return path_; }

  Status Create() {
    std::error_code ec;
    fs::remove_all(path_, ec);
    if (!fs::create_directories(path_, ec)) {
      return Status::Error(output_.string() + ": cannot write the dataset here (" + ec.message() +
                           ")");
    }
    return Status::Ok();
  }
  Status Publish() {
    std::error_code ec;
    const fs::path old = output_.string() + ".old-" + std::to_string(getpid());
    const bool replace = fs::exists(output_, ec) && !fs::is_empty(output_, ec);
    if (replace) fs::rename(output_, old, ec);
    if (!ec) fs::rename(path_, output_, ec);  // onto an empty folder, too
    if (ec) return Status::Error(output_.string() + ": cannot rename into place: " + ec.message());
    published_ = true;
    if (replace) fs::remove_all(old, ec);
    return Status::Ok();
  }

 private:
  fs::path output_, path_;
  bool published_ = false;
};

Status LinkViews(const std::vector<View>& views, const fs::path& into) {
  for (const View& v : views) {
    const std::string file_path = (*v.frame)["file_path"].get<std::string>();
    const fs::path from = ViewFile(v.shard->root, file_path), to = ViewFile(into, file_path);
    std::error_code ec;
    fs::create_directories(to.parent_path(), ec);
    fs::create_hard_link(from, to, ec);
    if (ec) fs::copy_file(from, to, ec);  // another filesystem
    if (ec) return Status::Error(to.string() + ": cannot write: " + ec.message());
  }
  return Status::Ok();
}

Status WriteTransforms(const ojson& doc, const fs::path& folder) {
  const std::string text = doc.dump(1) + "\n";
  // What the loader will read back must be a valid dataset; a failure here is a bug of the merge.
  if (auto ds = ParseDataset(text, folder, "merged transforms.json"); !ds.ok()) return ds.status();
  std::ofstream out(folder / "transforms.json", std::ios::binary);
  out << text;
  out.close();
  if (!out) return Status::Error((folder / "transforms.json").string() + ": cannot write");
  return Status::Ok();
}

}  // namespace

Result<MergeShardsReport> MergeShards(const MergeShardsOptions& o) {
  if (o.shards.empty()) return Status::Error("dataset merge: no shard given");
  std::vector<Shard> shards;
  for (const fs::path& root : o.shards) {
    auto s = ReadShard(root);
    if (!s.ok()) return s.status();
    shards.push_back(std::move(s.value()));
  }
  if (Status s = CheckShares(shards); !s.ok()) return s;
  if (Status s = CheckSameCapture(shards); !s.ok()) return s;
  auto views = CollectViews(shards);
  if (!views.ok()) return views.status();
  if (Status s = CheckOutput(o); !s.ok()) return s;
  PartialFolder partial(o.output);
  if (Status s = partial.Create(); !s.ok()) return s;
  if (Status s = LinkViews(views.value(), partial.path()); !s.ok()) return s;
  if (Status s = WriteTransforms(MergedDocument(shards, views.value()), partial.path()); !s.ok()) {
    return s;
  }
  if (Status s = partial.Publish(); !s.ok()) return s;
  return MergeShardsReport{static_cast<int>(shards.size()), static_cast<int>(views->size())};
}

}  // namespace lumitree
