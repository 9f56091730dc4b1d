#include "core/pcl/pcl_adapter.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <random>

#include "tests/support/status_matchers.h"

namespace vantage::pcl_adapter {
namespace {

TEST(EstimateNormals, RecoversATiltedPlaneFarFromTheOrigin) {
  // A 30 deg roof plane rising towards +x, in RD-like coordinates.
  std::mt19937_64 rng(1);
  std::uniform_real_distribution<double> u(0, 10);
  std::vector<Eigen::Vector3d> pts;
  for (int i = 0; i < 2000; ++i) {
    const double x = u(rng), y = u(rng);
    pts.emplace_back(85000 + x, 447000 + y, 10 + std::tan(M_PI / 6) * x);
  }
  auto n = EstimateNormals(pts, 12);
  ASSERT_OK(n);
  const Eigen::Vector3d expect = Eigen::Vector3d(-std::sin(M_PI / 6), 0, std::cos(M_PI / 6));
  int good = 0;
  for (const auto& v : *n) good += v.dot(expect) > 0.995;
  EXPECT_GT(good, 1900);
  EXPECT_THAT(EstimateNormals(pts, 2), ::vantage::testing::StatusIs(absl::StatusCode::kInvalidArgument, ::testing::_));
}

TEST(PoissonSurface, ReconstructsABox) {
  // Points on the five visible faces of a 10 x 10 x 6 m box and the ground
  // around it, with their outward normals.
  std::mt19937_64 rng(2);
  std::uniform_real_distribution<double> u(0, 1);
  std::vector<Eigen::Vector3d> pts, nrm;
  for (int i = 0; i < 6000; ++i) {
    pts.emplace_back(10 * u(rng), 10 * u(rng), 6);
    nrm.emplace_back(0, 0, 1);
  }
  for (int i = 0; i < 8000; ++i) {
    const double a = 10 * u(rng), z = 6 * u(rng);
    const int side = i % 4;
    const Eigen::Vector3d p = side == 0 ? Eigen::Vector3d(a, 0, z) : side == 1 ? Eigen::Vector3d(10, a, z)
                            : side == 2 ? Eigen::Vector3d(a, 10, z) : Eigen::Vector3d(0, a, z);
    const Eigen::Vector3d n = side == 0 ? Eigen::Vector3d(0, -1, 0) : side == 1 ? Eigen::Vector3d(1, 0, 0)
                            : side == 2 ? Eigen::Vector3d(0, 1, 0) : Eigen::Vector3d(-1, 0, 0);
    pts.push_back(p);
    nrm.push_back(n);
  }
  for (int i = 0; i < 6000; ++i) {
    const double x = -5 + 20 * u(rng), y = -5 + 20 * u(rng);
    if (x > 0 && x < 10 && y > 0 && y < 10) continue;
    pts.emplace_back(x, y, 0);
    nrm.emplace_back(0, 0, 1);
  }
  for (auto& p : pts) p += Eigen::Vector3d(85000, 447000, 0);  // RD-like
  auto mesh = PoissonSurface(pts, nrm, 7);
  ASSERT_OK(mesh);
  EXPECT_GT(mesh->triangles.size(), 500u);
  // The roof is reproduced: vertices above the box's centre lie near z = 6.
  int near_roof = 0, above_centre = 0;
  for (const auto& v : mesh->vertices) {
    if (v.x() > 85002 && v.x() < 85008 && v.y() > 447002 && v.y() < 447008 && v.z() > 3) {
      ++above_centre;
      near_roof += std::abs(v.z() - 6) < 0.5;
    }
  }
  EXPECT_GT(above_centre, 10);
  EXPECT_GT(near_roof, above_centre * 9 / 10);
  EXPECT_THAT(PoissonSurface(pts, {}, 7), ::vantage::testing::StatusIs(absl::StatusCode::kInvalidArgument, ::testing::_));
}

}  // namespace
}  // namespace vantage::pcl_adapter

#include <fstream>

#include "core/pcl/pcl_io.h"
#include "tests/support/temp_dir.h"

namespace vantage::pcl_adapter {
namespace {

TEST(ReadPointCloudFile, ReadsAsciiPlyAndPcd) {
  ::vantage::testing::TempDir dir;
  std::ofstream(dir.File("a.ply")) << "ply\nformat ascii 1.0\nelement vertex 3\nproperty float x\nproperty float y\n"
                                      "property float z\nend_header\n1 2 3\n4 5 6\n7 8 9\n";
  std::ofstream(dir.File("a.pcd")) << "# .PCD v0.7\nVERSION 0.7\nFIELDS x y z\nSIZE 4 4 4\nTYPE F F F\nCOUNT 1 1 1\n"
                                      "WIDTH 2\nHEIGHT 1\nVIEWPOINT 0 0 0 1 0 0 0\nPOINTS 2\nDATA ascii\n1 1 1\n2 2 2\n";
  auto ply = ReadPointCloudFile(dir.File("a.ply"), "ply");
  ASSERT_OK(ply);
  EXPECT_EQ(ply->size(), 3u);
  EXPECT_EQ(ply->points[2], Eigen::Vector3d(7, 8, 9));
  auto pcd = ReadPointCloudFile(dir.File("a.pcd"), "pcd");
  ASSERT_OK(pcd);
  EXPECT_EQ(pcd->size(), 2u);
}

TEST(ReadPointCloudFile, RejectsMalformedFiles) {
  ::vantage::testing::TempDir dir;
  std::ofstream(dir.File("bad.ply")) << "ply\nformat ascii 1.0\nelement vertex 3\nend_heade\n";
  EXPECT_FALSE(ReadPointCloudFile(dir.File("bad.ply"), "ply").ok());
  std::ofstream(dir.File("bad.pcd")) << "garbage\n";
  EXPECT_FALSE(ReadPointCloudFile(dir.File("bad.pcd"), "pcd").ok());
  EXPECT_FALSE(ReadPointCloudFile(dir.File("missing.ply"), "ply").ok());
  // Valid headers, truncated bodies.
  std::ofstream(dir.File("short.pcd")) << "VERSION 0.7\nFIELDS x y z\nSIZE 4 4 4\nTYPE F F F\nCOUNT 1 1 1\n"
                                          "WIDTH 5\nHEIGHT 1\nPOINTS 5\nDATA ascii\n1 1 1\n";
  auto short_pcd = ReadPointCloudFile(dir.File("short.pcd"), "pcd");
  EXPECT_TRUE(!short_pcd.ok() || short_pcd->size() <= 5u);
  std::ofstream(dir.File("short.ply")) << "ply\nformat binary_little_endian 1.0\nelement vertex 1000\n"
                                          "property float x\nproperty float y\nproperty float z\nend_header\nxx";
  auto short_ply = ReadPointCloudFile(dir.File("short.ply"), "ply");
  EXPECT_TRUE(!short_ply.ok() || short_ply->size() <= 1000u);
  std::ofstream(dir.File("noxyz.pcd")) << "VERSION 0.7\nFIELDS a b\nPOINTS 1\nDATA ascii\n1 2\n";
  EXPECT_THAT(ReadPointCloudFile(dir.File("noxyz.pcd"), "pcd"),
              ::vantage::testing::StatusIs(absl::StatusCode::kInvalidArgument, ::testing::HasSubstr("x, y and z")));
  EXPECT_FALSE(ReadPointCloudFile(dir.File("bad.ply"), "xyz").ok());
}

}  // namespace
}  // namespace vantage::pcl_adapter
