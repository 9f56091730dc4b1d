#pragma once

// A scene's plan footprints as map features, one per building, mesh part,
// covered area, path or camera (the GetSceneFootprints API, docs/rest.md):
// polygons with holes, traced from the faces that project onto the plan.
// The preview (footprints.h) fills and strokes a union of faces and needs
// no rings; a map feature does, so here the faces' boundary is chained into
// closed rings and the rings grouped into polygons.
//
// Frame: the input's CRS (x east, y north); units are the CRS's (metres for
// a projected CRS). Thread safety: the functions are pure; a PlanUnion or
// CoverageGrid is a value owned by one thread.

#include <Eigen/Core>
#include <cstdint>
#include <string>
#include <unordered_map>
#include <utility>
#include <vector>

#include "absl/status/statusor.h"
#include "core/common/cancel.h"
#include "core/detect/cell_mask.h"
#include "core/geometry/mesh.h"
#include "core/geometry/polygon.h"
#include "core/io/cityjson_reader.h"

namespace vantage::report {

// A plan polygon: rings[0] is the outer ring (counter-clockwise), the
// others its holes (clockwise). Rings are not closed.
struct PlanPolygon {
  std::vector<geometry::Ring2> rings;
};

enum class FeatureShape { kPolygon, kLineString, kPoint };

// One map feature.
struct SceneFeature {
  std::string id;
  FeatureShape shape = FeatureShape::kPolygon;
  std::vector<PlanPolygon> polygons;  // kPolygon: one, or a multipolygon
  std::vector<Eigen::Vector2d> path;  // kLineString (>= 2), kPoint (one)

  int64_t VertexCount() const;
};

// The union of plan faces as polygons. Faces are added with any winding
// (each is made counter-clockwise, its holes clockwise); an edge that two
// faces share in opposite directions is inside the union and cancels, so
// what is left is the union's boundary, interior on the left. Vertices
// closer than `weld` (CRS units; 1 mm for metres) are one vertex, so that
// faces stored with separate vertices still join. Faces that overlap
// instead of meeting at edges (stacked roofs, T-junctions) leave crossing
// rings: drawn, not exact.
//
// Memory: about 100 bytes per edge added.
class PlanUnion {
 public:
  explicit PlanUnion(double weld = 1e-3) : weld_(weld) {}

  // `rings[0]` outer, the rest holes; rings with fewer than 3 vertices or
  // no area are skipped, a face without an outer ring is skipped whole.
  void AddFace(const std::vector<geometry::Ring2>& rings);
  void AddTriangle(const Eigen::Vector2d& a, const Eigen::Vector2d& b,
                   const Eigen::Vector2d& c);
  size_t edge_count() const { return edges_.size(); }

  // The boundary as polygons, largest outer ring first; rings that enclose
  // no area (an edge traced out and back) are dropped. Cancelled when
  // `cancel` is set (polled every few thousand edges).
  absl::StatusOr<std::vector<PlanPolygon>> Trace(
      const CancelToken& cancel = NeverCancelled()) const;

 private:
  struct KeyHash {
    size_t operator()(const std::pair<int64_t, int64_t>& k) const {
      return std::hash<int64_t>()(k.first) * 0x9E3779B97F4A7C15ull ^
             std::hash<int64_t>()(k.second);
    }
  };
  uint32_t Vertex(const Eigen::Vector2d& p);
  void AddRing(const geometry::Ring2& ring, bool counter_clockwise);

  double weld_;
  std::unordered_map<std::pair<int64_t, int64_t>, uint32_t, KeyHash> ids_;
  std::vector<Eigen::Vector2d> points_;
  std::vector<uint64_t> edges_;  // from << 32 | to
};

// One feature per Building / BuildingPart (its CityJSON id): the union of
// its ground surfaces (CityJSON GroundSurface, or the faces facing down
// of a model without semantics), or of its roof surfaces when it has none
// (a roofs-only MultiSurface). A building with neither gives no feature.
// In file order. `weld` as PlanUnion's.
absl::StatusOr<std::vector<SceneFeature>> BuildingFeatures(
    const io::CityModel& model, double weld, const CancelToken& cancel);

// The plan silhouette of a mesh: the union of its triangles facing up
// (normal z > 0.05, as MeshFootprints; walls project to nothing and a
// closed shell's floor faces down), one feature per polygon, ids
// "mesh/<k>" from the largest. Triangles with indices out of range or no
// area are skipped. ResourceExhausted when more than `max_triangles` face
// up (the tracing memory is bounded by it).
absl::StatusOr<std::vector<SceneFeature>> MeshFeatures(
    const geometry::TriangleMesh& mesh, size_t max_triangles, double weld,
    const CancelToken& cancel);

// The area a point cloud covers: a grid over its plan bbox, a cell set
// when a point falls in it. Cells of `cell` (CRS units), enlarged so that
// the bbox is at most `max_side` cells a side. Memory: one byte a cell.
class CoverageGrid {
 public:
  CoverageGrid(const Eigen::Vector2d& min, const Eigen::Vector2d& max,
               double cell, int max_side = 256);
  // Points more than a cell outside the bbox (or not finite) are ignored.
  void Add(const Eigen::Vector2d& p);
  double cell() const { return mask_.cell(); }

  // The set cells with gaps narrower than `close_cells` closed (a road
  // without returns, a dark roof), traced along cell edges and simplified
  // by one cell (a staircase becomes its diagonal); largest first.
  std::vector<PlanPolygon> Outline(int close_cells = 3) const;

 private:
  static constexpr int kPad = 4;  // so that closing never meets the border
  detect::CellMask mask_;
};

// Douglas-Peucker (iterative: a hostile ring of a million vertices needs no
// deep stack) of a closed ring, split at its first vertex and the vertex
// farthest from it. Fewer than 3 vertices come back when the ring is
// thinner than `tolerance`; `tolerance` <= 0 returns the ring unchanged.
geometry::Ring2 SimplifyRing(const geometry::Ring2& ring, double tolerance);
// The same for an open path; its end points stay.
std::vector<Eigen::Vector2d> SimplifyPath(
    const std::vector<Eigen::Vector2d>& path, double tolerance);
// Every ring and path of `f`: an outer ring that would collapse keeps its
// vertices, a hole that would is dropped.
void SimplifyFeature(double tolerance, SceneFeature* f);

}  // namespace vantage::report
