#pragma once

// Object File Format meshes (the Princeton Shape Benchmark's OFF, as
// Geomview defines it): a header keyword "OFF" (or "COFF" with vertex
// colours, "NOFF" with vertex normals, "CNOFF"/"NCOFF"/"STOFF" variants),
// a counts line "vertices faces edges" (it may follow the keyword on the
// same line), the vertices "x y z [extra]" and the faces
// "n i0 i1 ... i(n-1) [colour]" with 0-based indices. '#' starts a
// comment anywhere on a line. Only the ASCII form is read ("OFF BINARY",
// 4OFF and nOFF are refused).
//
// Frame: the file's coordinates, taken as metres. Thread safety:
// reentrant.

#include <istream>
#include <string>

#include "absl/status/statusor.h"
#include "core/geometry/mesh.h"

namespace vantage::io {

struct OffOptions {
  // More vertices or triangles than this is ResourceExhausted (the same
  // caps and reasons as ObjOptions).
  size_t max_vertices = size_t{1} << 26;
  size_t max_triangles = size_t{1} << 27;
};

// Polygons are fan-triangulated (i0 i1 i2, i0 i2 i3, ...), keeping the
// file's winding. InvalidArgument naming the line for a bad header, counts
// the data cannot hold (checked against the stream's size before anything
// is reserved, when the stream is seekable), non-finite numbers, a face
// with fewer than 3 or out-of-range indices, a truncated file or no faces;
// ResourceExhausted past the caps.
absl::StatusOr<geometry::TriangleMesh> ReadOff(std::istream& in,
                                               const OffOptions& options = {});
absl::StatusOr<geometry::TriangleMesh> ReadOffFile(
    const std::string& path, const OffOptions& options = {});

}  // namespace vantage::io
