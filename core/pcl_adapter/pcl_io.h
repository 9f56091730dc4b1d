#pragma once

// PLY and PCD point clouds through PCL's readers (second PCL translation
// unit; see pcl_adapter.h for why PCL is fenced in).

#include <string>

#include "absl/status/statusor.h"
#include "core/geometry/mesh.h"
#include "core/geometry/point_cloud.h"

namespace vantage::pcl_adapter {

// format: "ply" or "pcd". Points get classification 0 (unknown); points
// with a NaN coordinate (PCL's "no measurement" in organised clouds) are
// skipped. The header is checked against the file size before PCL sees the
// file, so a small file cannot make PCL allocate for millions of points.
// InvalidArgument for an inconsistent header (counts the data cannot hold,
// WIDTH x HEIGHT != POINTS, unknown types, x/y/z not floats in a PCD), when
// PCL cannot read the file, for an infinite coordinate (naming the point),
// or when it holds no finite point.
absl::StatusOr<geometry::PointCloud> ReadPointCloudFile(
    const std::string& path, const std::string& format);

// A PLY polygon mesh (ascii, binary_little_endian or binary_big_endian):
// the "vertex" element's x, y, z (any scalar type) and the "face"
// element's list "vertex_indices" (or "vertex_index"), polygons
// fan-triangulated keeping the file's winding; other elements and
// properties are skipped.
//
// Parsed here rather than by pcl::io::loadPLYFile into a PolygonMesh:
// PCL trusts every list count of the data (a face's count sizes a vector
// before its indices are read) and keeps no bound on the indices, so a
// few hostile bytes could make the server allocate gigabytes or index out
// of range. This reader checks the header's counts against the file size
// before reserving, bounds every list by the bytes left, and checks every
// index. InvalidArgument for an inconsistent header, no vertex x/y/z, no
// face list, a truncated body, a non-finite coordinate, an index out of
// range or a face of fewer than 3 vertices (all naming the element);
// NotFound for a missing file. Thread safety: reentrant.
absl::StatusOr<geometry::TriangleMesh> ReadMeshFile(const std::string& path);

}  // namespace vantage::pcl_adapter
