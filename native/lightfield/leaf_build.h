// The steps that turn samples into leaves (native/README.md, "Samples"), shared by the build that
// holds every sample (lightfield/light_field.h) and the one that holds a bucket of leaves at a
// time (lightfield/bucketed_build.h). Each step over a range of leaves needs only those leaves'
// samples; the neighbourhood steps need only the leaves' own tables.
#pragma once

#include <Eigen/Core>
#include <functional>
#include <span>
#include <vector>

#include "lightfield/leaf_order.h"
#include "lightfield/light_field.h"
#include "lightfield/unproject.h"

namespace lumitree {

// Decodes and unprojects the train views, in parallel batches handed to `sink` in view order, so
// that the samples (in view order, then pixel order) do not depend on scheduling. Fails on a
// view that cannot be read, or on what `sink` returns.
Status LoadTrainViews(const Dataset& ds, const std::vector<ViewCamera>& cameras,
                      const LightFieldOptions& options, const ViewSink& sink);

// A build's samples: the selection's stored ones if it has them, else the train views decoded.
Status LoadBuildSamples(const Dataset& ds, const std::vector<ViewCamera>& cameras,
                        const LightFieldOptions& options, const SampleSelection* selection,
                        const ViewSink& sink);

// Puts `lf->samples` (one range of the samples, in view order, the first being sample
// `first_sample` of all) into (leaf key, view, pixel) order in place, and appends their leaves'
// keys to `keys` and first samples to `lf->leaf_offset`. Sorts 8-byte records where the key and
// the index fit one word, 12-byte ones otherwise (lightfield/leaf_order.h).
void SortIntoLeaves(const std::vector<ViewCamera>& cameras, const OctreeGrid& grid,
                    uint64_t first_sample, int threads, std::vector<uint64_t>* keys,
                    LightField* lf);

// Leaves [begin, end): their mean points, and the sums of their samples' directions towards the
// cameras.
void GatherLeaves(const std::vector<ViewCamera>& cameras, size_t begin, size_t end, int threads,
                  LightField* lf, std::vector<Eigen::Vector3f>* towards_cameras);

// Leaves [begin, end): each leaf's own plane and rectangle, and each sample's offset on it, which
// replaces the sample's distance (lightfield/sample.h). Needs the neighbourhood normals.
void FitSurfels(const std::vector<ViewCamera>& cameras, size_t begin, size_t end,
                const std::vector<Eigen::Vector3f>& towards_cameras,
                const LightFieldOptions& options, LightField* lf);

// Over every leaf, from the leaves' tables alone: the neighbourhood normals the surfels fall back
// on (before FitSurfels), and the rectangles grown towards their neighbours (after it, from the
// fitted surfels of all leaves, so that the growth does not depend on the order of the leaves).
void EstimateNeighbourhoodNormals(const std::vector<Eigen::Vector3f>& towards_cameras,
                                  const LightFieldOptions& options, LightField* lf);
void GrowSurfels(const LightFieldOptions& options, LightField* lf);

// Every step above over `lf->samples` (all of the light field's, in view order) on `grid`: the
// leaves, their tables and surfels, and the samples in leaf order.
void BuildLeaves(const std::vector<ViewCamera>& cameras, const OctreeGrid& grid,
                 const LightFieldOptions& options, LightField* lf);

}  // namespace lumitree
