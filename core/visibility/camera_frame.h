#pragma once

// The camera of a 5-DOF viewpoint (paper 002 sec. 2.1: position x, y, z,
// heading kappa and gimbal pitch phi; roll omega = 0, held by the gimbal)
// as a rotation and a pinhole projection. The one definition of "where a
// viewpoint looks" shared by visibility, precision and the planners.
//
// Frames: world = the scene's projected CRS (x east, y north, z up,
// metres). Camera frame (photogrammetric, Foerstner & Wrobel 2016 sec.
// 12.1): x to the image's right, y to the image's top, z backwards (the
// optical axis looks along -z), so a point in front has z_cam < 0 and its
// image coordinates are x_img = -c * x_cam / z_cam, y_img = -c * y_cam /
// z_cam (the collinearity equations, 002 eq. 3).
//
// Angles: heading clockwise from grid north, radians (the mission's
// heading); pitch 0 = horizontal, -pi/2 = nadir (the gimbal's). At nadir
// the image's top points along the heading, which is the convention of
// viewpoints::Viewpoint for nadir networks.

#include <Eigen/Core>
#include <optional>

#include "core/viewpoints/camera.h"

namespace vantage::visibility {

struct ViewPose {
  Eigen::Vector3d position = Eigen::Vector3d::Zero();  // scene CRS, metres
  double heading_rad = 0;                  // clockwise from grid north
  double pitch_rad = -1.5707963267948966;  // 0 horizontal, -pi/2 nadir
};

// Unit viewing direction (the optical axis) of a heading and pitch:
// (sin h cos p, cos h cos p, sin p).
Eigen::Vector3d ViewDirection(double heading_rad, double pitch_rad);

// Heading and pitch that look along `direction` (need not be unit; must be
// non-zero). Straight down or up: heading 0.
void HeadingPitchOf(const Eigen::Vector3d& direction, double* heading_rad,
                    double* pitch_rad);

// Rotation from world to camera frame: rows are the camera's x (right),
// y (up in the image) and z (backwards) axes in world coordinates.
Eigen::Matrix3d WorldToCamera(double heading_rad, double pitch_rad);

// A pose's rotation and intrinsics, for projecting many points.
class CameraFrame {
 public:
  CameraFrame(const ViewPose& pose, const viewpoints::CameraModel& camera);

  // Image coordinates of `point` in pixels from the principal point (x
  // right, y up), or nullopt when it is behind the camera (z_cam >= 0).
  std::optional<Eigen::Vector2d> Project(const Eigen::Vector3d& point) const;
  // Inside the image rectangle shrunk by `margin_px` on every side (the
  // field-of-view constraint, 003 eq. 3; 001 constraint 5).
  bool InImage(const Eigen::Vector3d& point, double margin_px = 0) const;

  const Eigen::Matrix3d& rotation() const { return r_; }  // world->camera
  const Eigen::Vector3d& position() const { return position_; }
  Eigen::Vector3d direction() const { return -r_.row(2).transpose(); }
  double focal_px() const { return focal_px_; }
  double half_width_px() const { return half_w_; }
  double half_height_px() const { return half_h_; }

 private:
  Eigen::Matrix3d r_;
  Eigen::Vector3d position_;
  double focal_px_;
  double half_w_;
  double half_h_;
};

}  // namespace vantage::visibility
