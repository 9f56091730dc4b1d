#pragma once

#include <istream>
#include <string>
#include <vector>

#include "absl/status/statusor.h"
#include "core/geometry/mesh.h"

namespace vantage::io {

// A Wavefront OBJ mesh: polygons fan-triangulated, grouped by the latest
// `o`, `g` or `usemtl` name (3dfier writes one group per material:
// Building, BuildingWall, Terrain, ...).
struct ObjMesh {
  geometry::TriangleMesh mesh;
  std::vector<std::string> groups;     // group names, in order of appearance
  std::vector<int> group_of_triangle;  // index into groups, -1 for none
};

struct ObjOptions {
  // More vertices or triangles than this is ResourceExhausted. A face line
  // fans into one triangle per index, so a file can need ~8x its size in
  // mesh memory; the caps bound that, and keep indices within the int of
  // geometry::TriangleMesh. The defaults (~1.6 GB and ~2 GB of mesh) exceed
  // any city-scale model vantage plans over.
  size_t max_vertices = size_t{1} << 26;
  size_t max_triangles = size_t{1} << 27;
};

// Streams `v` and `f` records (1-based or negative indices, `v/vt/vn`
// forms); ignores vt, vn, comments and unknown records. InvalidArgument with
// the line number for bad numbers, out-of-range indices or faces with fewer
// than 3 vertices.
absl::StatusOr<ObjMesh> ReadObj(std::istream& in,
                                const ObjOptions& options = {});
absl::StatusOr<ObjMesh> ReadObjFile(const std::string& path,
                                    const ObjOptions& options = {});

}  // namespace vantage::io
