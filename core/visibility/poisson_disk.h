#pragma once

// Poisson-disk sampling of a triangle mesh's surface (001 sec. 2.1: "the
// radius of Poisson disks equals the GSD"; 002 sec. 2.1): no two samples
// closer than `spacing_m` (Euclidean, 3D), the surface covered maximally
// (no point of it farther than about `spacing_m` from a sample), each
// sample with its facet's outward normal. Samples whose normal's z is
// below -cos(downward_tolerance) are marked kDownward (kept, not dropped).
//
// Method: dart throwing on a presample at most spacing / 2 apart (Corsini
// et al. 2012), so every surface point is closer than 1.5 spacings to a
// sample (measured worst ~1.1, 99th percentile ~0.9 on the test
// buildings) and a sample takes ~1.55 spacing^2 of surface. Degenerate
// triangles get no samples. Time O(area / spacing^2 + triangles), memory
// O(samples); progress and cancel every few thousand presample points.
//
// Deterministic for `seed`. Frame: the mesh's CRS, metres.

#include <cstdint>
#include <vector>

#include "absl/status/statusor.h"
#include "core/common/cancel.h"
#include "core/common/progress.h"
#include "core/geometry/mesh.h"
#include "core/visibility/surface_sample.h"

namespace vantage::visibility {

struct PoissonDiskParams {
  double spacing_m = 0.5;
  // A facet whose normal is within this angle of straight down is
  // downward-facing (default 10 degrees: what a drone can never see).
  double downward_tolerance_rad = 0.17453292519943295;
  uint64_t seed = 1;
  // InvalidArgument (naming the spacing) rather than allocate more.
  size_t max_samples = 20'000'000;
};

// InvalidArgument for an empty mesh, a non-positive spacing or more than
// max_samples samples expected (area / spacing^2 estimate); Cancelled.
absl::StatusOr<std::vector<SurfaceSample>> PoissonDiskSample(
    const geometry::TriangleMesh& mesh, const PoissonDiskParams& params,
    const CancelToken& cancel, ProgressSink& progress);

}  // namespace vantage::visibility
