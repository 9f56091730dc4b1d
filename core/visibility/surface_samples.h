#pragma once

#include <random>
#include <vector>

#include "core/geometry/mesh.h"
#include "core/geometry/polygon.h"
#include "core/visibility/visibility_rate.h"

namespace vantage::visibility {

// Surface points resampled uniformly on `mesh` (paper 000 section 2.3:
// "resampled to a regular point density"), `density` per m^2, with their
// triangle's unit normal; only triangles whose centroid lies inside
// `region` (plan rings; everything if empty). Deterministic for `rng`.
std::vector<SurfacePoint> SampleSurface(
    const geometry::TriangleMesh& mesh,
    const std::vector<geometry::Ring2>& region, double density,
    std::mt19937_64& rng);

}  // namespace vantage::visibility
