#pragma once

// PLY and PCD point clouds through PCL's readers (second PCL translation
// unit; see pcl_adapter.h for why PCL is fenced in).

#include <string>

#include "absl/status/statusor.h"
#include "core/geometry/point_cloud.h"

namespace vantage::pcl_adapter {

// format: "ply" or "pcd". Points get classification 0 (unknown).
// InvalidArgument when PCL cannot read the file or it holds no finite point.
absl::StatusOr<geometry::PointCloud> ReadPointCloudFile(const std::string& path, const std::string& format);

}  // namespace vantage::pcl_adapter
