#include "fit/terms.h"

#include <algorithm>

#include "fit/bounds.h"

namespace lumitree {
namespace {

// The effects the capture knows (blender_addon/lumitree/core/effects.py).
constexpr std::string_view kKnownEffects[] = {"direct_highlights",
                                              "shadows",
                                              "diffuse_interreflection",
                                              "glossy_interreflection",
                                              "transmission",
                                              "caustics",
                                              "sensor_8bit",
                                              "environment_light"};

// Samples above the clip level (by more than float rounding) that a clipping sensor could not
// have recorded.
Result<uint64_t> SamplesAboveOne(const LightField& lf) {
  uint64_t above = 0;
  const Status s = lf.ForEachLeafRange([&](size_t begin, size_t end) {
    for (size_t leaf = begin; leaf < end; ++leaf) {
      for (const LightFieldSample& x : lf.SamplesOf(leaf))
        above += x.rgb().maxCoeff() > kSensorCountAbove;
    }
  });
  if (!s.ok()) return s;
  return above;
}

Status ChooseClipLevel(const DatasetEffects& effects,
                       const std::function<Result<uint64_t>()>& samples_above_one,
                       ReconstructionTerms* t) {
  if (!effects.Has("sensor_8bit")) return Status::Ok();
  const auto counted = samples_above_one();
  if (!counted.ok()) return counted.status();
  const uint64_t above = counted.value();
  if (above > 0) {
    t->notes.push_back("sensor_8bit is declared, but " + std::to_string(above) +
                       " samples exceed 1: following the samples, clipping is recognised from "
                       "plateaus");
    return Status::Ok();
  }
  t->clip_level = 1.0;
  t->notes.push_back("sensor_8bit: samples at 1 bound the model from below (clip level 1)");
  return Status::Ok();
}

// One note per unknown effect, for the first kListedUnknown, then one for the rest: the notes are
// stored in the model within ReconstructionTerms' bounds, whatever the dataset declares. A name
// too long or with control characters is named by its length.
void NoteUnknownEffects(const DatasetEffects& effects, ReconstructionTerms* t) {
  constexpr size_t kListedUnknown = 8, kLongestName = 64;
  size_t unknown = 0;
  for (const std::string& e : effects.simulated) {
    if (std::find(std::begin(kKnownEffects), std::end(kKnownEffects), e) != std::end(kKnownEffects))
      continue;
    if (++unknown > kListedUnknown) continue;
    const bool plain = e.size() <= kLongestName && ReconstructionTerms::IsPrintableNote(e);
    const std::string name = plain ? e : "(a name of " + std::to_string(e.size()) + " bytes)";
    t->notes.push_back("unknown effect " + name + " ignored");
  }
  if (unknown > kListedUnknown) {
    t->notes.push_back("and " + std::to_string(unknown - kListedUnknown) +
                       " more unknown effects ignored");
  }
}

}  // namespace

Result<ReconstructionTerms> ChooseTerms(const DatasetEffects& effects, const LightField& lf) {
  return ChooseTerms(effects, [&] { return SamplesAboveOne(lf); });
}

Result<ReconstructionTerms> ChooseTerms(
    const DatasetEffects& effects, const std::function<Result<uint64_t>()>& samples_above_one) {
  ReconstructionTerms t;
  t.declared = effects.declared;
  if (!effects.declared) {
    t.notes.push_back(
        "no effects declared: shadow rays traced, clipping recognised from plateaus, reflected "
        "environment fitted where the held-out views call for it");
    return t;
  }
  t.shadow_rays = effects.Has("shadows");
  if (!t.shadow_rays) t.notes.push_back("shadows not declared: no shadow rays traced");
  if (Status s = ChooseClipLevel(effects, samples_above_one, &t); !s.ok()) return s;
  t.environment = effects.Has("environment_light") || effects.Has("glossy_interreflection");
  if (!t.environment) {
    t.notes.push_back(
        "neither environment_light nor glossy_interreflection declared: no reflected "
        "environment fitted");
  }
  NoteUnknownEffects(effects, &t);
  return t;
}

}  // namespace lumitree
