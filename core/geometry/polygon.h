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

// Outer rings with their holes, for writers of polygons (GeoJSON, the
// footprints API): each group is an outer ring followed by the holes
// inside it. Outer rings are the ones whose signed area has the sign of
// the net area of all rings (so both winding conventions work), holes the
// others; a hole goes to the smallest outer ring containing its first
// vertex, and one outside every outer ring is left out (no polygon can
// hold it). Rings with fewer than 3 vertices are skipped. The pointers
// point into `rings`. O(holes x outer rings) bbox tests.
std::vector<std::vector<const Ring2*>> GroupRings(
    const std::vector<Ring2>& rings);

}  // namespace vantage::geometry
