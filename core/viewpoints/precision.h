#pragma once

// Theoretical precision of a surface point from the views that see it:
// the covariance of multi-view forward intersection from the linearised
// collinearity equations (002 eq. 3; 001 sec. 2.1 after Foerstner & Wrobel
// 2016), each image coordinate with standard deviation sigma_px, and its
// error ellipsoid (001 eq. 3): semi-axes s * sqrt(lambda_i) with
// s = sqrt(chi2(0.95, 3)) = 2.796.
//
// Frame: scene CRS, metres. Pure functions; thread-safe.

#include <Eigen/Core>
#include <optional>
#include <span>

#include "core/viewpoints/camera.h"
#include "core/visibility/camera_frame.h"

namespace vantage::viewpoints {

// sqrt of the 95 % quantile of chi-square with 3 degrees of freedom (001
// eq. 3 quotes 2.796).
inline constexpr double kEllipsoidScale95 = 2.7954834829151074;

// The 3x3 covariance (m^2) of `point` intersected from `views` (each
// contributing two rows of 002 eq. 3, weighted 1/sigma^2 with sigma =
// sigma_px pixels), or nullopt when the normal matrix is singular (fewer
// than two views, or all rays parallel: reciprocal condition below 1e-12),
// a view has the point behind it, or sigma_px is not positive.
std::optional<Eigen::Matrix3d> IntersectionCovariance(
    const Eigen::Vector3d& point, std::span<const visibility::ViewPose> views,
    const CameraModel& camera, double sigma_px);

struct ErrorEllipsoid {
  // Semi-axes in metres, descending (a[0] is the semi-major axis m of 002
  // sec. 2.2), at the confidence of `scale`.
  Eigen::Vector3d semi_axes = Eigen::Vector3d::Zero();
  // Unit axes as columns, in the order of semi_axes (col 0: major axis).
  Eigen::Matrix3d axes = Eigen::Matrix3d::Identity();
};

ErrorEllipsoid EllipsoidOf(const Eigen::Matrix3d& covariance,
                           double scale = kEllipsoidScale95);

// EllipsoidOf(*IntersectionCovariance(...), scale) with one eigen
// decomposition (of the normal matrix N: Cov = N^-1 has N's eigenvectors
// with reciprocal eigenvalues), for the per-sample loops of the planner;
// nullopt where IntersectionCovariance is.
std::optional<ErrorEllipsoid> IntersectionEllipsoid(
    const Eigen::Vector3d& point, std::span<const visibility::ViewPose> views,
    const CameraModel& camera, double sigma_px,
    double scale = kEllipsoidScale95);

// sin of the angle between a viewing ray and an ellipsoid's major axis
// (psi of 002 eq. 2 and 4): 1 when the ray is perpendicular to it.
double SinToMajorAxis(const ErrorEllipsoid& e, const Eigen::Vector3d& ray);

}  // namespace vantage::viewpoints
