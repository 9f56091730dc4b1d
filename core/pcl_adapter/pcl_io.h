#pragma once

// PLY and PCD point clouds through PCL's readers (second PCL translation
// unit; see pcl_adapter.h for why PCL is fenced in).

#include <string>

#include "absl/status/statusor.h"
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

}  // namespace vantage::pcl_adapter
