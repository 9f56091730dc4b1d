#include "core/viewpoints/precision.h"

#include <Eigen/Eigenvalues>
#include <cmath>

namespace vantage::viewpoints {

namespace {

// Below this reciprocal condition number (lambda_min / lambda_max of the
// normal matrix) the intersection is treated as singular: parallel rays
// or a single view leave one direction undetermined, and rounding then
// produces huge but finite variances rather than an exact zero pivot.
constexpr double kMinRcond = 1e-12;

}  // namespace

namespace {

// The eigen decomposition of the normal matrix N = sum A^T A / sigma^2 of
// the views, or nullopt (see IntersectionCovariance).
std::optional<Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d>> NormalMatrixEigen(
    const Eigen::Vector3d& point, std::span<const visibility::ViewPose> views,
    const CameraModel& camera, double sigma_px) {
  if (views.size() < 2 || !(sigma_px > 0) || !std::isfinite(sigma_px)) {
    return std::nullopt;
  }
  const double c = camera.focal_length_m / camera.pixel_size_m;  // pixels
  if (!(c > 0) || !std::isfinite(c)) return std::nullopt;
  Eigen::Matrix3d n = Eigen::Matrix3d::Zero();
  for (const visibility::ViewPose& v : views) {
    const Eigen::Matrix3d r =
        visibility::WorldToCamera(v.heading_rad, v.pitch_rad);
    const Eigen::Vector3d p = r * (point - v.position);
    // The optical axis looks along -z (camera_frame.h): a point in front
    // has p.z < 0.
    if (!(p.z() < 0)) return std::nullopt;
    // Collinearity (002 eq. 3; Foerstner & Wrobel 2016 eq. 12.35):
    // x = -c p_x / p_z, y = -c p_y / p_z with p = R (X - X0). Their
    // Jacobians with respect to the object point X are
    //   dx/dX = -(c r_1 + x r_3) / p_z,  dy/dX = -(c r_2 + y r_3) / p_z,
    // the rows of eq. 3 divided by the depth (which turns the condition
    // equations into pixels per metre).
    const double x = -c * p.x() / p.z();
    const double y = -c * p.y() / p.z();
    const Eigen::RowVector3d ax = -(c * r.row(0) + x * r.row(2)) / p.z();
    const Eigen::RowVector3d ay = -(c * r.row(1) + y * r.row(2)) / p.z();
    n.noalias() += ax.transpose() * ax + ay.transpose() * ay;
  }
  n /= sigma_px * sigma_px;
  // N is symmetric positive semi-definite: its eigen decomposition gives
  // both the condition test and the inverse.
  Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> eig(n);
  if (eig.info() != Eigen::Success) return std::nullopt;
  const Eigen::Vector3d& lambda = eig.eigenvalues();  // ascending
  if (!(lambda(2) > 0) || !std::isfinite(lambda(2)) ||
      !(lambda(0) > kMinRcond * lambda(2))) {
    return std::nullopt;
  }
  return eig;
}

}  // namespace

std::optional<Eigen::Matrix3d> IntersectionCovariance(
    const Eigen::Vector3d& point, std::span<const visibility::ViewPose> views,
    const CameraModel& camera, double sigma_px) {
  const auto eig = NormalMatrixEigen(point, views, camera, sigma_px);
  if (!eig) return std::nullopt;
  const Eigen::Matrix3d& v = eig->eigenvectors();
  return Eigen::Matrix3d(v * eig->eigenvalues().cwiseInverse().asDiagonal() *
                         v.transpose());
}

std::optional<ErrorEllipsoid> IntersectionEllipsoid(
    const Eigen::Vector3d& point, std::span<const visibility::ViewPose> views,
    const CameraModel& camera, double sigma_px, double scale) {
  const auto eig = NormalMatrixEigen(point, views, camera, sigma_px);
  if (!eig) return std::nullopt;
  // N's smallest eigenvalue is the covariance's largest: already in the
  // ellipsoid's descending order.
  ErrorEllipsoid e;
  for (int i = 0; i < 3; ++i) {
    e.semi_axes(i) = scale / std::sqrt(eig->eigenvalues()(i));
    e.axes.col(i) = eig->eigenvectors().col(i);
  }
  if (e.axes.determinant() < 0) e.axes.col(2) = -e.axes.col(2);
  return e;
}

ErrorEllipsoid EllipsoidOf(const Eigen::Matrix3d& covariance, double scale) {
  const Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> eig(covariance);
  ErrorEllipsoid e;
  if (eig.info() != Eigen::Success) return e;
  // Eigen sorts ascending; the ellipsoid wants the major axis first (001
  // eq. 3: semi-axes s * sqrt(lambda_i)).
  for (int i = 0; i < 3; ++i) {
    const double lambda = eig.eigenvalues()(2 - i);
    e.semi_axes(i) = scale * std::sqrt(std::max(lambda, 0.0));
    e.axes.col(i) = eig.eigenvectors().col(2 - i);
  }
  // A right-handed frame, so that `axes` is a rotation.
  if (e.axes.determinant() < 0) e.axes.col(2) = -e.axes.col(2);
  return e;
}

double SinToMajorAxis(const ErrorEllipsoid& e, const Eigen::Vector3d& ray) {
  const double len = ray.norm();
  if (!(len > 0)) return 0;
  return std::min(1.0, e.axes.col(0).cross(ray).norm() / len);
}

}  // namespace vantage::viewpoints
