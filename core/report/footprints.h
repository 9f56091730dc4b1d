#pragma once

// Plan footprints of the scenes a mission preview shows
// (core/report/preview.h): building outlines from a city model or a mesh.
// Plain geometry in, plain geometry out, in the input's CRS (metres); the
// caller transforms them into the preview's CRS.
//
// Thread safety: pure functions.

#include <Eigen/Core>
#include <vector>

#include "core/geometry/mesh.h"
#include "core/geometry/polygon.h"
#include "core/io/cityjson_reader.h"

namespace vantage::report {

struct PlanFootprints {
  // Rings to fill as one union (PreviewInput::footprint_fill).
  std::vector<geometry::Ring2> fill;
  // Outlines to stroke (PreviewInput::footprint_outline).
  std::vector<std::vector<Eigen::Vector2d>> outline;
};

// Every building's ground surfaces (CityJSON GroundSurface, or the faces
// facing down of a model without semantics) projected to the plan; a
// building without any (a roofs-only MultiSurface) contributes its roof
// surfaces instead. The outline is the building's boundary edges only
// (holes included): edges two of its faces share, as in a ground surface
// stored as triangles, are inside the footprint and left out.
PlanFootprints CityModelFootprints(const io::CityModel& model);

// The plan silhouette of a mesh: its triangles that face up (normal z >
// 0.05; walls project to nothing) fill the union, and their boundary edges
// (the edges of one such triangle only, matched by endpoints to the
// millimetre, so that separately stored vertices still join) are the
// outline. Degenerate triangles are skipped.
PlanFootprints MeshFootprints(const geometry::TriangleMesh& mesh);

// The rectangle of a bbox (counter-clockwise), for a scene drawn as its
// extent (a point cloud). Empty when the bbox is empty.
geometry::Ring2 ExtentRing(const Eigen::Vector2d& min,
                           const Eigen::Vector2d& max);

}  // namespace vantage::report
