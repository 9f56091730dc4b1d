#pragma once

// Completeness of a prior flight (paper 001 sec. 2.1): the dense-matching
// (DIM) point cloud of a first flight compared with Poisson-disk samples
// of the model.
//   - hole index, eq. 1: f_h(s) = sum over the k nearest DIM points p of
//     w(d_ps) exp(-(1 - n_p . n_s)^2 / sigma_s), w(d) = exp(-4 d / d_m),
//     d_m the largest distance among the k neighbours; small f_h: a hole;
//   - curvature index, eq. 2: f_c(s) = sum over the DIM points within
//     radius R of (1 - exp(-k r_p)), r_p the normal change rate (surface
//     variation lambda_0 / (lambda_0 + lambda_1 + lambda_2) of p's
//     neighbourhood); large f_c: vegetation-like, not reconstructable;
//   - incomplete samples: f_h below hole_threshold and not vegetation;
//     grouped into regions (samples within region_link_m), regions with
//     fewer than min_region_samples dropped as noise.
// DIM normals are estimated here by PCA over the DIM cloud's own k
// same-surface neighbours (see same_surface_deg; nanoflann), each flipped to
// agree with the outward normal of its nearest sample (one orientation per DIM
// point: a point on the front of a thin wall does not confirm a sample on its
// back). d_m and the sum of eq. 1 run over the knn nearest same-surface
// neighbours within max_distance_m only. vegetation is set wherever the
// curvature test holds (a property of the sample, hole or not); a hole is
// incomplete only when it is not vegetation and the sample's state is neither
// kDownward nor kUnreachable (no view can be planned for it). The indices
// are computed for every sample.
//
// Cost: O(m normal_knn log m) for the DIM normals, O(n (knn + |R-ball|)
// log m) for the indices (n samples, m DIM points), about O(n) for the
// regions (hash grid + union-find). Memory O(n + m).
//
// Frame: scene CRS, metres. Thread safety: reentrant; the spans are read
// only during the call.

#include <Eigen/Core>
#include <span>
#include <vector>

#include "absl/status/statusor.h"
#include "core/common/cancel.h"
#include "core/common/progress.h"
#include "core/visibility/surface_sample.h"

namespace vantage::viewpoints {

struct CompletenessParams {
  int knn = 16;              // neighbours of eq. 1
  double sigma_s = 0.018;    // eq. 1 (Wu et al. 2014)
  double curvature_k = 8.0;  // eq. 2
  double radius_m = 0.5;     // R of eq. 2: the Poisson-disk radius
  int normal_knn = 12;       // DIM normals by PCA
  // A sample is a hole when f_h < hole_threshold * knn (the index of a
  // perfectly matching neighbourhood is about sum w(d) ~ knn * e^-2).
  double hole_threshold = 0.05;
  // Vegetation when the mean (1 - exp(-k r_p)) over the radius exceeds
  // this (f_c normalised by the neighbour count).
  double curvature_threshold = 0.5;
  // A DIM point farther than this from a sample does not count for it
  // (a sample with no DIM point within it is a hole outright).
  double max_distance_m = 1.0;
  double region_link_m = 1.0;
  int min_region_samples = 5;
  // A DIM point lies on "the same surface" as a sample when the normal of
  // the DIM point's nearest sample is within this angle of the sample's
  // normal (degrees, (0, 180]); only those enter the sample's eq. 1
  // neighbourhood and each other's PCA, so that building edges do not
  // read as holes. 180 turns the filter off (the paper's plain kNN).
  double same_surface_deg = 60.0;
};

struct CompletenessResult {
  std::vector<float> hole_index;       // f_h per sample
  std::vector<float> curvature_index;  // f_c per sample
  std::vector<uint8_t> incomplete;     // 1: plan views for it
  std::vector<uint8_t> vegetation;     // 1: filtered out by f_c
  std::vector<int32_t> region;         // region id of incomplete, else -1
  int region_count = 0;
  int incomplete_count = 0;
};

// InvalidArgument for bad params, a cloud of fewer than 3 points, a
// non-finite point or a sample without a finite position and unit normal;
// Cancelled. No samples: an empty result. Progress stage "completeness".
absl::StatusOr<CompletenessResult> AnalyzeCompleteness(
    std::span<const visibility::SurfaceSample> samples,
    std::span<const Eigen::Vector3d> dim_points,
    const CompletenessParams& params, const CancelToken& cancel,
    ProgressSink& progress);

}  // namespace vantage::viewpoints
