#pragma once

// The target of a `reconstruct` job as one triangle mesh: every Building /
// BuildingPart of a CityJSON model (any LoD; ground surfaces optional), or
// a mesh file (OBJ, PLY, OFF). Triangles are oriented outward (a closed
// shell wound inward is flipped; open surfaces keep the file's winding and
// are reported), degenerate triangles dropped and counted.
//
// Orientation, per connected shell (vertices with equal coordinates
// joined; CityJSON buildings never joined with each other): a shell whose
// every edge is shared an even number of times is closed and flipped when
// its signed volume is negative; a shell closed only geometrically
// (T-junctions, common in LoD2) is decided by a ray-parity vote from a few
// of its largest triangles; a shell where no ray shows an inside is open.
// Orientation runs before ground faces are left out, so dropping the floor
// does not open the shells. Mesh files are one "building" with id "mesh";
// OBJ terrain groups are kept (only CityJSON knows ground faces).
//
// Frame: the file's CRS, metres. Thread safety: reentrant.

#include <string>
#include <vector>

#include "absl/status/statusor.h"
#include "core/common/cancel.h"
#include "core/geometry/mesh.h"

namespace vantage::reconstruct {

struct TargetMeshOptions {
  bool include_ground = false;  // CityJSON GroundSurface faces
  size_t max_triangles = 20'000'000;
};

struct TargetMesh {
  geometry::TriangleMesh mesh;
  // The terrain datum for the safety altitude: the lowest vertex of the
  // model (the ground under a building), metres.
  double ground_z = 0;
  int building_count = 0;  // CityJSON; 1 for a mesh file
  int degenerate_dropped = 0;
  int flipped_shells = 0;
  // CityJSON: the building of each triangle (index into building_ids).
  std::vector<int> building_of_triangle;
  std::vector<std::string> building_ids;
  std::vector<std::string> notes;
};

// `format`: "cityjson", "cityjsonseq", "obj", "ply", "off".
// InvalidArgument for a malformed file, no triangles or more than
// max_triangles; Cancelled.
absl::StatusOr<TargetMesh> LoadTargetMesh(const std::string& path,
                                          const std::string& format,
                                          const TargetMeshOptions& options,
                                          const CancelToken& cancel);

}  // namespace vantage::reconstruct
