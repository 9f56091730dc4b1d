#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <vector>

#include "absl/status/statusor.h"

namespace vantage::geometry {

// A planar (or nearly planar) 3D polygon: rings[0] is the outer boundary,
// the others are holes; rings are not closed (last != first).
using Polygon3 = std::vector<std::vector<Eigen::Vector3d>>;

// Newell's normal of a ring: its direction is the ring's orientation (right
// hand), its length twice the projected area. Robust for non-convex and
// slightly non-planar rings.
Eigen::Vector3d NewellNormal(const std::vector<Eigen::Vector3d>& ring);

// Area of the polygon (outer minus holes), m^2, measured on its Newell plane.
double PolygonArea(const Polygon3& polygon);

// Triangulates a polygon with holes by ear clipping after bridging the holes
// into the outer ring (Eberly, "Triangulation by Ear Clipping", 2002).
// Returns index triples into the concatenation of the rings' vertices
// (outer first, then holes in order), oriented like the outer ring.
// Repeated consecutive vertices and collinear spikes are tolerated; a
// polygon with no area gives no triangles. InvalidArgument for rings with
// fewer than 3 vertices or non-finite coordinates.
absl::StatusOr<std::vector<Eigen::Vector3i>> TriangulatePolygon(
    const Polygon3& polygon);

}  // namespace vantage::geometry
