#include "core/visibility/camera_frame.h"

#include <cmath>

namespace vantage::visibility {

Eigen::Vector3d ViewDirection(double heading_rad, double pitch_rad) {
  const double cp = std::cos(pitch_rad);
  return {std::sin(heading_rad) * cp, std::cos(heading_rad) * cp,
          std::sin(pitch_rad)};
}

void HeadingPitchOf(const Eigen::Vector3d& direction, double* heading_rad,
                    double* pitch_rad) {
  const double horizontal = std::hypot(direction.x(), direction.y());
  *pitch_rad = std::atan2(direction.z(), horizontal);
  *heading_rad =
      horizontal > 0 ? std::atan2(direction.x(), direction.y()) : 0.0;
}

Eigen::Matrix3d WorldToCamera(double heading_rad, double pitch_rad) {
  const double sh = std::sin(heading_rad), ch = std::cos(heading_rad);
  const double sp = std::sin(pitch_rad), cp = std::cos(pitch_rad);
  const Eigen::Vector3d forward(sh * cp, ch * cp, sp);
  // Roll 0: the image's x axis stays horizontal, to the right of the
  // heading; its y axis is forward's derivative by pitch (up in the image).
  const Eigen::Vector3d right(ch, -sh, 0.0);
  const Eigen::Vector3d up(-sh * sp, -ch * sp, cp);
  Eigen::Matrix3d r;
  r.row(0) = right.transpose();
  r.row(1) = up.transpose();
  r.row(2) = -forward.transpose();
  return r;
}

CameraFrame::CameraFrame(const ViewPose& pose,
                         const viewpoints::CameraModel& camera)
    : r_(WorldToCamera(pose.heading_rad, pose.pitch_rad)),
      position_(pose.position),
      focal_px_(camera.focal_length_m / camera.pixel_size_m),
      half_w_(0.5 * camera.width_px),
      half_h_(0.5 * camera.height_px) {}

std::optional<Eigen::Vector2d> CameraFrame::Project(
    const Eigen::Vector3d& point) const {
  const Eigen::Vector3d c = r_ * (point - position_);
  if (!(c.z() < 0)) return std::nullopt;
  return Eigen::Vector2d(-focal_px_ * c.x() / c.z(),
                         -focal_px_ * c.y() / c.z());
}

bool CameraFrame::InImage(const Eigen::Vector3d& point,
                          double margin_px) const {
  const auto p = Project(point);
  return p && std::abs(p->x()) <= half_w_ - margin_px &&
         std::abs(p->y()) <= half_h_ - margin_px;
}

}  // namespace vantage::visibility
