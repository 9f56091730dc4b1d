// Tests of core/viewpoints/precision (issue 9).
#include "core/viewpoints/precision.h"

#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <cmath>
#include <vector>

namespace vantage::viewpoints {
namespace {

using visibility::ViewPose;

constexpr double kPi = 3.14159265358979323846;

ViewPose Nadir(double x, double y, double z) {
  ViewPose p;
  p.position = {x, y, z};
  p.heading_rad = 0;
  p.pitch_rad = -kPi / 2;
  return p;
}

ViewPose LookAt(const Eigen::Vector3d& from, const Eigen::Vector3d& target) {
  ViewPose p;
  p.position = from;
  visibility::HeadingPitchOf(target - from, &p.heading_rad, &p.pitch_rad);
  return p;
}

double FocalPx(const CameraModel& cam) {
  return cam.focal_length_m / cam.pixel_size_m;
}

// Parallel axes up to sign.
void ExpectParallel(const Eigen::Vector3d& a, const Eigen::Vector3d& b,
                    double tol) {
  EXPECT_NEAR(std::abs(a.normalized().dot(b.normalized())), 1.0, tol)
      << a.transpose() << " vs " << b.transpose();
}

// The stereo normal case (Foerstner & Wrobel 2016 sec. 13.2.4; Kraus):
// two nadir images at height H, baseline B along x, focal length c
// pixels, image coordinates with sigma pixels. For the point midway below
// the base the image coordinates are x' = +-c B / (2H), y' = 0 and the
// Jacobians of eq. 3 are (c, 0, +-x') / H and (0, c, 0) / H, so
//   N = (c/H)^2 / sigma^2 diag(2, 2, 2 (B / 2H)^2)
// and the covariance is diagonal with
//   sigma_X = sigma_Y = sigma H / (sqrt(2) c),
//   sigma_Z = sqrt(2) sigma H^2 / (B c)
// (the textbook sigma_Z = H^2 / (B c) sigma_px with the parallax's
// sigma_px = sqrt(2) sigma).
TEST(IntersectionCovariance, StereoNormalCaseMatchesClosedForm) {
  const CameraModel cam;
  const double c = FocalPx(cam);
  const double h = 30, b = 12, sigma = 0.7;
  const std::vector<ViewPose> views = {Nadir(100 - b / 2, 50, h + 5),
                                       Nadir(100 + b / 2, 50, h + 5)};
  const Eigen::Vector3d point(100, 50, 5);
  const auto cov = IntersectionCovariance(point, views, cam, sigma);
  ASSERT_TRUE(cov.has_value());
  const double sxy = sigma * h / (std::sqrt(2.0) * c);
  const double sz = std::sqrt(2.0) * sigma * h * h / (b * c);
  EXPECT_NEAR((*cov)(0, 0), sxy * sxy, 1e-9 * sxy * sxy);
  EXPECT_NEAR((*cov)(1, 1), sxy * sxy, 1e-9 * sxy * sxy);
  EXPECT_NEAR((*cov)(2, 2), sz * sz, 1e-9 * sz * sz);
  EXPECT_NEAR((*cov)(0, 1), 0, 1e-9 * sxy * sxy);
  EXPECT_NEAR((*cov)(0, 2), 0, 1e-9 * sxy * sxy);
  EXPECT_NEAR((*cov)(1, 2), 0, 1e-9 * sxy * sxy);

  const ErrorEllipsoid e = EllipsoidOf(*cov);
  EXPECT_NEAR(e.semi_axes(0), kEllipsoidScale95 * sz, 1e-9 * sz);
  EXPECT_NEAR(e.semi_axes(1), kEllipsoidScale95 * sxy, 1e-9 * sxy);
  EXPECT_NEAR(e.semi_axes(2), kEllipsoidScale95 * sxy, 1e-9 * sxy);
  ExpectParallel(e.axes.col(0), Eigen::Vector3d::UnitZ(), 1e-12);
  // X and Y are equally precise: the minor axes span the horizontal plane.
  EXPECT_NEAR(e.axes.col(1).z(), 0, 1e-9);
  EXPECT_NEAR(e.axes.col(2).z(), 0, 1e-9);
  EXPECT_NEAR(e.axes.col(1).dot(e.axes.col(2)), 0, 1e-12);
  // sin psi: a vertical ray is along the major axis, a horizontal one
  // perpendicular to it.
  EXPECT_NEAR(SinToMajorAxis(e, {0, 0, 5}), 0, 1e-9);
  EXPECT_NEAR(SinToMajorAxis(e, {3, 4, 0}), 1, 1e-9);
  EXPECT_NEAR(SinToMajorAxis(e, {1, 0, 1}), std::sqrt(0.5), 1e-9);
}

// Convergent pair: two views at distance D looking at the point at
// +-alpha from the vertical in the xz plane. The point is on both optical
// axes (x' = y' = 0), so each view adds (c/D)^2 (I - d d^T) and
//   Cov = sigma^2 (D/c)^2 diag(1 / (2 cos^2 a), 1/2, 1 / (2 sin^2 a)):
// three distinct axes (Z, X, Y for alpha < 45 deg).
TEST(IntersectionCovariance, ConvergentPairHasThreeDistinctAxes) {
  const CameraModel cam;
  const double c = FocalPx(cam);
  const double d = 25, alpha = 20 * kPi / 180, sigma = 1.3;
  const Eigen::Vector3d point(3, -2, 1);
  const std::vector<ViewPose> views = {
      LookAt(point + d * Eigen::Vector3d(std::sin(alpha), 0, std::cos(alpha)),
             point),
      LookAt(point + d * Eigen::Vector3d(-std::sin(alpha), 0, std::cos(alpha)),
             point)};
  const auto cov = IntersectionCovariance(point, views, cam, sigma);
  ASSERT_TRUE(cov.has_value());
  const double k = sigma * sigma * (d / c) * (d / c);
  const Eigen::Vector3d expected(k / (2 * std::cos(alpha) * std::cos(alpha)),
                                 k / 2,
                                 k / (2 * std::sin(alpha) * std::sin(alpha)));
  for (int i = 0; i < 3; ++i) {
    EXPECT_NEAR((*cov)(i, i), expected(i), 1e-9 * expected(i));
  }
  const ErrorEllipsoid e = EllipsoidOf(*cov);
  EXPECT_NEAR(e.semi_axes(0), kEllipsoidScale95 * std::sqrt(expected(2)),
              1e-9 * e.semi_axes(0));
  EXPECT_NEAR(e.semi_axes(1), kEllipsoidScale95 * std::sqrt(expected(0)),
              1e-9 * e.semi_axes(1));
  EXPECT_NEAR(e.semi_axes(2), kEllipsoidScale95 * std::sqrt(expected(1)),
              1e-9 * e.semi_axes(2));
  ExpectParallel(e.axes.col(0), Eigen::Vector3d::UnitZ(), 1e-12);
  ExpectParallel(e.axes.col(1), Eigen::Vector3d::UnitX(), 1e-12);
  ExpectParallel(e.axes.col(2), Eigen::Vector3d::UnitY(), 1e-12);
  EXPECT_NEAR(e.axes.determinant(), 1, 1e-12);
}

TEST(IntersectionCovariance, SingularOrBehindIsNullopt) {
  const CameraModel cam;
  const Eigen::Vector3d point(0, 0, 0);
  const ViewPose a = Nadir(-5, 0, 30);
  EXPECT_FALSE(IntersectionCovariance(point, {}, cam, 1).has_value());
  EXPECT_FALSE(IntersectionCovariance(point, std::vector<ViewPose>{a}, cam, 1)
                   .has_value());
  // Coincident views: the ray direction stays undetermined.
  EXPECT_FALSE(
      IntersectionCovariance(point, std::vector<ViewPose>{a, a}, cam, 1)
          .has_value());
  // Two views on one line through the point (parallel rays).
  const ViewPose far = LookAt({-10, 0, 60}, point);
  const ViewPose near = LookAt({-5, 0, 30}, point);
  EXPECT_FALSE(
      IntersectionCovariance(point, std::vector<ViewPose>{near, far}, cam, 1)
          .has_value());
  // The point behind a view (a nadir view below it).
  const ViewPose below = Nadir(5, 0, -30);
  EXPECT_FALSE(
      IntersectionCovariance(point, std::vector<ViewPose>{a, below}, cam, 1)
          .has_value());
  // sigma must be positive.
  const ViewPose b = Nadir(5, 0, 30);
  EXPECT_TRUE(IntersectionCovariance(point, std::vector<ViewPose>{a, b}, cam, 1)
                  .has_value());
  EXPECT_FALSE(
      IntersectionCovariance(point, std::vector<ViewPose>{a, b}, cam, 0)
          .has_value());
}

TEST(IntersectionCovariance, MoreViewsShrinkTheEllipsoid) {
  const CameraModel cam;
  const Eigen::Vector3d point(0, 0, 0);
  std::vector<ViewPose> views = {LookAt({-8, 0, 30}, point),
                                 LookAt({8, 0, 30}, point)};
  double previous = std::numeric_limits<double>::infinity();
  const Eigen::Vector3d extra[] = {{0, 10, 28}, {0, -10, 28}, {6, 6, 25}};
  for (int i = 0; i <= 3; ++i) {
    if (i > 0) views.push_back(LookAt(extra[i - 1], point));
    const auto cov = IntersectionCovariance(point, views, cam, 1);
    ASSERT_TRUE(cov.has_value());
    const double m = EllipsoidOf(*cov).semi_axes(0);
    EXPECT_LT(m, previous) << i;
    previous = m;
  }
  // Twice sigma doubles every semi-axis.
  const auto c1 = IntersectionCovariance(point, views, cam, 1);
  const auto c2 = IntersectionCovariance(point, views, cam, 2);
  EXPECT_NEAR(EllipsoidOf(*c2).semi_axes(2), 2 * EllipsoidOf(*c1).semi_axes(2),
              1e-12);
}

// The covariance does not depend on the image's roll (a rotation of the
// two image rows leaves A^T A unchanged), so turning the whole
// configuration by any rotation Q and re-aiming the 5-DOF views gives
// Q Cov Q^T.
TEST(IntersectionCovariance, RotatingTheConfigurationRotatesTheEllipsoid) {
  const CameraModel cam;
  const Eigen::Vector3d point(2, 1, 0);
  const std::vector<Eigen::Vector3d> centres = {
      {-6, 0, 28}, {9, 3, 25}, {1, -11, 22}};
  // Off-axis: the views look at a point beside the target.
  const Eigen::Vector3d aim(3, 0, 1);
  std::vector<ViewPose> views;
  for (const auto& c : centres) views.push_back(LookAt(c, aim));
  const auto cov = IntersectionCovariance(point, views, cam, 1);
  ASSERT_TRUE(cov.has_value());
  const Eigen::Matrix3d q =
      Eigen::AngleAxisd(0.7, Eigen::Vector3d(0.3, -0.5, 0.8).normalized())
          .toRotationMatrix();
  const Eigen::Vector3d pivot(10, 20, 5);
  const auto turn = [&](const Eigen::Vector3d& p) {
    return Eigen::Vector3d(pivot + q * (p - pivot));
  };
  std::vector<ViewPose> turned;
  for (const auto& c : centres) turned.push_back(LookAt(turn(c), turn(aim)));
  const auto cov2 = IntersectionCovariance(turn(point), turned, cam, 1);
  ASSERT_TRUE(cov2.has_value());
  const Eigen::Matrix3d expected = q * *cov * q.transpose();
  EXPECT_LT((*cov2 - expected).norm(), 1e-9 * expected.norm());
  const ErrorEllipsoid e1 = EllipsoidOf(*cov), e2 = EllipsoidOf(*cov2);
  for (int i = 0; i < 3; ++i) {
    EXPECT_NEAR(e2.semi_axes(i), e1.semi_axes(i), 1e-9 * e1.semi_axes(i));
    ExpectParallel(e2.axes.col(i), q * e1.axes.col(i), 1e-9);
  }
}

TEST(IntersectionEllipsoid, EqualsTheEllipsoidOfTheCovariance) {
  const CameraModel cam;
  const Eigen::Vector3d point(1, 2, 3);
  const std::vector<ViewPose> views = {LookAt({-7, 1, 30}, point),
                                       LookAt({9, 4, 27}, {2, 2, 3}),
                                       LookAt({0, -12, 25}, point)};
  const auto cov = IntersectionCovariance(point, views, cam, 0.8);
  const auto fast = IntersectionEllipsoid(point, views, cam, 0.8, 2.0);
  ASSERT_TRUE(cov.has_value());
  ASSERT_TRUE(fast.has_value());
  const ErrorEllipsoid slow = EllipsoidOf(*cov, 2.0);
  for (int i = 0; i < 3; ++i) {
    EXPECT_NEAR(fast->semi_axes(i), slow.semi_axes(i),
                1e-9 * slow.semi_axes(i));
    ExpectParallel(fast->axes.col(i), slow.axes.col(i), 1e-9);
  }
  EXPECT_NEAR(fast->axes.determinant(), 1, 1e-12);
  EXPECT_FALSE(IntersectionEllipsoid(point, std::span(views).first(1), cam, 1)
                   .has_value());
}

// chi2(0.95, 3): the CDF of chi-square with 3 degrees of freedom is
// erf(sqrt(x/2)) - sqrt(2x/pi) exp(-x/2).
TEST(EllipsoidOf, ScaleIsTheChiSquare95Quantile) {
  const double x = kEllipsoidScale95 * kEllipsoidScale95;
  const double cdf =
      std::erf(std::sqrt(x / 2)) - std::sqrt(2 * x / kPi) * std::exp(-x / 2);
  EXPECT_NEAR(cdf, 0.95, 1e-12);
  EXPECT_NEAR(kEllipsoidScale95, 2.7955, 5e-5);
  // scale multiplies sqrt(lambda).
  const Eigen::Matrix3d cov = Eigen::Vector3d(4, 9, 1).asDiagonal();
  const ErrorEllipsoid e = EllipsoidOf(cov, 2.0);
  EXPECT_DOUBLE_EQ(e.semi_axes(0), 6);
  EXPECT_DOUBLE_EQ(e.semi_axes(1), 4);
  EXPECT_DOUBLE_EQ(e.semi_axes(2), 2);
  ExpectParallel(e.axes.col(0), Eigen::Vector3d::UnitY(), 1e-15);
  ExpectParallel(e.axes.col(1), Eigen::Vector3d::UnitX(), 1e-15);
  EXPECT_DOUBLE_EQ(EllipsoidOf(cov).semi_axes(0), 3 * kEllipsoidScale95);
}

TEST(SinToMajorAxis, ZeroRayIsZero) {
  ErrorEllipsoid e;
  EXPECT_EQ(SinToMajorAxis(e, Eigen::Vector3d::Zero()), 0);
  EXPECT_NEAR(SinToMajorAxis(e, {0, 1, 0}), 1, 1e-15);  // axes = identity
}

}  // namespace
}  // namespace vantage::viewpoints
