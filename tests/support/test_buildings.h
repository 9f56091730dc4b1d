#pragma once

// Generated target scenes for the reconstruct tests and benches (issue 9):
// closed, outward-wound triangle meshes in a local metric frame, ground at
// z = 0 (not part of the mesh unless asked), each building a prism over a
// plan polygon (with holes: a courtyard). Deterministic.

#include <Eigen/Core>
#include <vector>

#include "core/geometry/mesh.h"

namespace vantage::testing {

// A plan ring, counter-clockwise (holes clockwise), not closed.
using PlanRing = std::vector<Eigen::Vector2d>;

// Appends the prism over `outer` (and `holes`) from z0 to z1: floor facing
// down, roof up, walls out (into a courtyard for holes). `max_edge_m` > 0
// splits every wall into quads at most that wide and tall and the roof and
// floor by a grid, so the mesh has many small triangles (10k-1M for the
// bench) instead of a few long slivers.
void AddPrism(geometry::TriangleMesh* mesh, const PlanRing& outer,
              const std::vector<PlanRing>& holes, double z0, double z1,
              double max_edge_m = 0);

// 40 x 30 m L (two wings 12 m deep), 15 m high.
geometry::TriangleMesh LShapedBuilding(double max_edge_m = 0);
// 40 x 40 m block, 14 m high, around a 16 x 16 m courtyard (concave).
geometry::TriangleMesh CourtyardBuilding(double max_edge_m = 0);
// A 20 x 20 x 6 m ground storey under a 30 x 30 x 8 m upper block
// cantilevered 5 m on every side (the upper block's underside faces down).
geometry::TriangleMesh OverhangBuilding(double max_edge_m = 0);
// A 12 x 12 x 60 m tower 10 m beside a 50 x 25 x 8 m hall.
geometry::TriangleMesh TowerAndHall(double max_edge_m = 0);

// A square ground plate centred at (cx, cy), z = 0, facing up.
void AddGround(geometry::TriangleMesh* mesh, double cx, double cy,
               double half_size_m, double max_edge_m = 0);

}  // namespace vantage::testing
