#pragma once

// Camera poses of a prior flight (the camera network that is input to
// paper 001): a CSV with a header row naming its columns.
//   id, x, y, z                       required
//   omega, phi, kappa                 photogrammetric angles, degrees
//                                     (Metashape / Pix4D export convention)
//   or yaw, pitch, roll               drone angles, degrees (yaw clockwise
//                                     from north, pitch 0 horizontal,
//                                     -90 nadir)
//   focal_mm, pixel_um, width_px, height_px   optional intrinsics per row
// Separators: comma, semicolon or tab; '#' lines are comments; a
// Metashape "#Label X Y Z Omega Phi Kappa" header is accepted.
//
// Hostile input: bounded line length and row count, every number checked
// finite and in range; errors name the line and the column.

#include <Eigen/Core>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "absl/status/statusor.h"

namespace vantage::io {

struct CameraIntrinsics {
  double focal_length_m = 0;
  double pixel_size_m = 0;
  int width_px = 0;
  int height_px = 0;
};

struct CameraPoseRecord {
  std::string id;
  Eigen::Vector3d position = Eigen::Vector3d::Zero();  // file CRS, metres
  // The viewing direction as mission angles: heading clockwise from grid
  // north, pitch 0 horizontal / -pi/2 nadir, roll about the optical axis.
  double heading_rad = 0;
  double pitch_rad = -1.5707963267948966;
  double roll_rad = 0;
  std::optional<CameraIntrinsics> intrinsics;
};

struct CameraPoseLimits {
  size_t max_rows = 1'000'000;
  size_t max_line_bytes = 4096;
};

// InvalidArgument naming the line (and column) for anything malformed.
absl::StatusOr<std::vector<CameraPoseRecord>> ParseCameraPoses(
    std::string_view text, const CameraPoseLimits& limits = {});
absl::StatusOr<std::vector<CameraPoseRecord>> ReadCameraPosesFile(
    const std::string& path, const CameraPoseLimits& limits = {});

}  // namespace vantage::io
