#include "appearance/model.h"

#include "appearance/diffuse_appearance.h"
#include "appearance/raw_appearance.h"
#include "util/parallel.h"
#include "util/progress.h"

namespace lumitree {

std::string_view MethodName(Method m) {
  switch (m) {
    case Method::kRaw: return "raw";
    case Method::kDiffuse: return "diffuse";
    case Method::kIntuitive: return "intuitive";
    case Method::kPhong: return "phong";
    case Method::kSh2: return "sh2";
    case Method::kSh3: return "sh3";
    case Method::kGlobal: return "global";
    case Method::kAuto: return "auto";
  }
  return "unknown";
}

std::optional<Method> ParseMethod(std::string_view name) {
  for (uint32_t v = 0; v <= static_cast<uint32_t>(Method::kAuto); ++v) {
    if (MethodName(static_cast<Method>(v)) == name) return static_cast<Method>(v);
  }
  return std::nullopt;
}

bool MethodImplemented(Method m) { return m == Method::kRaw || m == Method::kDiffuse; }

Status FitOptions::Check() const {
  if (!MethodImplemented(method)) {
    return Status::Error("--method " + std::string(MethodName(method)) +
                         ": not implemented in this version (available: raw, diffuse)");
  }
  if (!IsPowerOfTwo(quadtree_edge) || quadtree_edge < 2 ||
      quadtree_edge > DirectionQuadtree::kMaxEdge) {
    return Status::Error("--quadtree-edge: expected a power of two in [2, 4096]");
  }
  return Status::Ok();
}

Result<std::unique_ptr<Appearance>> DeserializeAppearance(Method method, ByteReader& in,
                                                          size_t leaf_count) {
  switch (method) {
    case Method::kRaw: return RawAppearance::Deserialize(in, leaf_count);
    case Method::kDiffuse: return std::unique_ptr<Appearance>(new DiffuseAppearance());
    default:
      return Status::Error("method " + std::string(MethodName(method)) +
                           " is not readable by this version");
  }
}

Result<Model> FitModel(const LightField& lf, const FitOptions& options) {
  if (Status s = options.Check(); !s.ok()) return s;
  const size_t leaves = lf.leaf_count();
  const DirectionFrame frame;  // the seed's axis, world +Z
  Model model;
  model.method = options.method;
  model.background_estimator = options.background;
  model.voxel_m = lf.voxel_m;
  model.quadtree_edge = options.quadtree_edge;
  model.sample_count = lf.samples.size();
  model.position_m = lf.leaf_position_m;
  model.background_rgb.resize(leaves);

  // Per leaf: its quadtree, then the background over the quadtree elements (one colour per
  // observed direction, as in the seed), in parallel with per-leaf output slots. Only the raw
  // model keeps the quadtrees; for the others they live one leaf at a time.
  const bool keep_quadtrees = options.method == Method::kRaw;
  std::vector<DirectionQuadtree> quadtrees(keep_quadtrees ? leaves : 0);
  std::vector<uint32_t> element_count(leaves);
  {
    Progress progress("reconstruct: fitting leaves", leaves, options.progress);
    ParallelRanges(leaves, options.threads, [&](size_t begin, size_t end, int) {
      std::vector<Eigen::Vector3f> colours;
      for (size_t i = begin; i < end; ++i) {
        DirectionQuadtree q = DirectionQuadtree::Build(lf.SamplesOf(i), frame, options.quadtree_edge);
        colours.clear();
        for (const auto& e : q.elements()) colours.push_back(e.rgb);
        model.background_rgb[i] = EstimateBackground(colours, options.background);
        element_count[i] = static_cast<uint32_t>(q.elements().size());
        if (keep_quadtrees) quadtrees[i] = std::move(q);
        if ((i - begin) % 4096 == 0) progress.Advance(std::min<size_t>(4096, end - i));
      }
    });
  }
  uint64_t elements = 0;
  for (uint32_t c : element_count) elements += c;
  model.raw_bytes = kModelFixedBytes + leaves * kCommonBytesPerLeaf +
                    RawAppearance::PayloadBytesFor(leaves, elements);
  if (keep_quadtrees) {
    auto raw = std::make_unique<RawAppearance>(options.quadtree_edge, frame);
    for (const auto& q : quadtrees) raw->AddLeaf(q);
    model.appearance = std::move(raw);
  } else {
    model.appearance = std::make_unique<DiffuseAppearance>();
  }
  return model;
}

}  // namespace lumitree
