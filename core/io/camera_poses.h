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
//                                     (all four or none; a row may leave
//                                     all four empty)
// Separators: comma, semicolon or tab, else runs of spaces (Pix4D), chosen
// per line (tab > ';' > ','): Metashape writes a comma-separated "#
// PhotoID, X, Y, Z, Omega, Phi, Kappa, r11, ..." header over tab-separated
// rows. '#' lines are comments, except that before the header a '#' line
// naming id, x, y and z is the header (Metashape "#Label X/Easting ...").
// Accepted aliases: id = label, photoid, imagename, image, name, filename;
// x = easting, x/easting; y = northing, y/northing; z = altitude,
// z/altitude, height; yaw = heading; a "_deg" suffix on the angles. Other
// columns (accuracies, rotation matrix entries, *_est) are ignored.
// Exactly one angle set: both or a partial set is an error.
//
// omega/phi/kappa (PATB convention, Pix4D and Metashape): the rotation
// M = R_x(omega) R_y(phi) R_z(kappa) has the camera's right, image-up and
// backward axes (in the world frame x east, y north, z up) as its columns,
// i.e. X_cam = M^T (X - X0), and the camera looks along -z_cam: all zero
// is nadir with the image top to north. See MissionAnglesFromOmegaPhiKappa.
//
// Hostile input: bounded line length and row count, every number checked
// finite and in range (|x|, |y|, |z| <= 1e9 m, angles within +-720 deg,
// pitch within +-90 deg, ids 1..256 bytes and unique); errors name the
// line and the column. Nothing is allocated ahead of what was read.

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
// Heading wrapped to [0, 2 pi), roll to [-pi, pi). Thread safety: reentrant.
absl::StatusOr<std::vector<CameraPoseRecord>> ParseCameraPoses(
    std::string_view text, const CameraPoseLimits& limits = {});
// Streams the file a line at a time (io::LineReader); NotFound if it cannot
// be opened, else as ParseCameraPoses.
absl::StatusOr<std::vector<CameraPoseRecord>> ReadCameraPosesFile(
    const std::string& path, const CameraPoseLimits& limits = {});

// Mission angles (radians) of a camera whose orientation is given as
// photogrammetric omega, phi, kappa (radians, PATB, see above): the
// optical axis is (sin h cos p, cos h cos p, sin p) with h the heading
// clockwise from north and p the pitch; the roll turns the image clockwise
// about the optical axis (seen from behind the camera) from "image top
// towards the sky". Exactly nadir (or zenith), the heading is where the
// image top points and the roll is 0; near nadir the heading follows the
// tilt direction and the roll takes the rest of the image rotation.
struct MissionAngles {
  double heading_rad = 0;  // [0, 2 pi)
  double pitch_rad = 0;    // [-pi/2, pi/2]
  double roll_rad = 0;     // [-pi, pi)
};
MissionAngles MissionAnglesFromOmegaPhiKappa(double omega_rad, double phi_rad,
                                             double kappa_rad);

}  // namespace vantage::io
