#pragma once

// Plan polygons: the vocabulary of detect (ROI outlines), viewpoints
// (keep ranges, inclined-roof regions) and visibility (surface regions).

#include <Eigen/Core>
#include <vector>

namespace vantage::geometry {

// A plan (x, y) ring in the scene CRS, metres, not closed. Outer rings are
// counter-clockwise, holes clockwise.
using Ring2 = std::vector<Eigen::Vector2d>;

// Shoelace area: > 0 for a counter-clockwise ring, m^2.
double SignedArea(const Ring2& ring);
// Even-odd point-in-polygon over all rings (holes subtract).
bool Contains(const std::vector<Ring2>& rings, const Eigen::Vector2d& p);

}  // namespace vantage::geometry
