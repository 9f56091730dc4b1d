#include "core/visibility/camera_frame.h"

#include <gtest/gtest.h>

#include <Eigen/LU>
#include <cmath>
#include <numbers>

namespace vantage::visibility {
namespace {

constexpr double kPi = std::numbers::pi;

TEST(CameraFrameTest, DirectionOfHeadingAndPitch) {
  EXPECT_TRUE(ViewDirection(0, 0).isApprox(Eigen::Vector3d(0, 1, 0)));
  EXPECT_TRUE(ViewDirection(kPi / 2, 0).isApprox(Eigen::Vector3d(1, 0, 0)));
  EXPECT_TRUE(
      ViewDirection(0.3, -kPi / 2).isApprox(Eigen::Vector3d(0, 0, -1), 1e-12));
  const Eigen::Vector3d d = ViewDirection(kPi, -kPi / 4);
  EXPECT_NEAR(d.y(), -std::sqrt(0.5), 1e-12);
  EXPECT_NEAR(d.z(), -std::sqrt(0.5), 1e-12);
}

TEST(CameraFrameTest, HeadingPitchRoundTrip) {
  for (double h : {0.0, 0.7, 2.0, -2.5}) {
    for (double p : {-1.5, -0.6, 0.0, 0.4}) {
      double h2 = 0, p2 = 0;
      HeadingPitchOf(3.0 * ViewDirection(h, p), &h2, &p2);
      EXPECT_NEAR(p2, p, 1e-12);
      EXPECT_NEAR(std::remainder(h2 - h, 2 * kPi), 0, 1e-12);
    }
  }
  double h = 1, p = 0;
  HeadingPitchOf({0, 0, -2}, &h, &p);
  EXPECT_EQ(h, 0);
  EXPECT_NEAR(p, -kPi / 2, 1e-12);
}

TEST(CameraFrameTest, RotationIsProperAndLooksAlongMinusZ) {
  for (double h : {0.0, 1.1, -2.9}) {
    for (double p : {-kPi / 2, -0.5, 0.0}) {
      const Eigen::Matrix3d r = WorldToCamera(h, p);
      EXPECT_TRUE((r * r.transpose()).isIdentity(1e-12));
      EXPECT_NEAR(r.determinant(), 1.0, 1e-12);
      EXPECT_TRUE(
          (r * ViewDirection(h, p)).isApprox(Eigen::Vector3d(0, 0, -1)));
      // Roll 0: the image's x axis is horizontal.
      EXPECT_NEAR(r(0, 2), 0, 1e-12);
    }
  }
}

TEST(CameraFrameTest, NadirImageTopPointsAlongHeading) {
  const Eigen::Matrix3d r = WorldToCamera(0, -kPi / 2);
  EXPECT_TRUE(r.row(0).isApprox(Eigen::RowVector3d(1, 0, 0)));  // east
  EXPECT_TRUE(r.row(1).isApprox(Eigen::RowVector3d(0, 1, 0)));  // north
}

TEST(CameraFrameTest, ProjectsLikeAPinhole) {
  viewpoints::CameraModel cam;  // 8.8 mm, 2.41 um: c = 3651.5 px
  const ViewPose pose{{0, 0, 100}, 0, -kPi / 2};
  const CameraFrame f(pose, cam);
  const double c = cam.focal_length_m / cam.pixel_size_m;
  EXPECT_NEAR(f.focal_px(), c, 1e-9);
  // 10 m east and 5 m north of nadir, 100 m below.
  const auto p = f.Project({10, 5, 0});
  ASSERT_TRUE(p.has_value());
  EXPECT_NEAR(p->x(), c * 0.1, 1e-9);
  EXPECT_NEAR(p->y(), c * 0.05, 1e-9);
  EXPECT_FALSE(f.Project({0, 0, 150}).has_value());  // behind
  EXPECT_TRUE(f.InImage({0, 0, 0}));
  // Half the image width is 2736 px: 74.9 m at 100 m; 80 m is outside.
  EXPECT_FALSE(f.InImage({80, 0, 0}));
  EXPECT_TRUE(f.InImage({70, 0, 0}));
  EXPECT_FALSE(f.InImage({70, 0, 0}, 400));
}

TEST(CameraFrameTest, ObliqueViewSeesWhatItFaces) {
  viewpoints::CameraModel cam;
  // Looking east, 30 deg down, from 50 m west of a point at the origin.
  const double p = -kPi / 6;
  const ViewPose pose{{-50 * std::cos(p), 0, -50 * std::sin(p)}, kPi / 2, p};
  const CameraFrame f(pose, cam);
  const auto q = f.Project({0, 0, 0});
  ASSERT_TRUE(q.has_value());
  EXPECT_NEAR(q->norm(), 0, 1e-6);
  // A point north of the target appears left (north is left when facing
  // east).
  const auto n = f.Project({0, 5, 0});
  ASSERT_TRUE(n.has_value());
  EXPECT_LT(n->x(), 0);
}

}  // namespace
}  // namespace vantage::visibility
