#include "core/pcl_adapter/pcl_adapter.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>
#include <sys/wait.h>

#include <cerrno>
#include <chrono>
#include <random>
#include <thread>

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
  const Eigen::Vector3d expect =
      Eigen::Vector3d(-std::sin(M_PI / 6), 0, std::cos(M_PI / 6));
  int good = 0;
  for (const auto& v : *n) good += v.dot(expect) > 0.995;
  EXPECT_GT(good, 1900);
  EXPECT_THAT(EstimateNormals(pts, 2),
              ::vantage::testing::StatusIs(absl::StatusCode::kInvalidArgument,
                                           ::testing::_));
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
    const Eigen::Vector3d p = side == 0   ? Eigen::Vector3d(a, 0, z)
                              : side == 1 ? Eigen::Vector3d(10, a, z)
                              : side == 2 ? Eigen::Vector3d(a, 10, z)
                                          : Eigen::Vector3d(0, a, z);
    const Eigen::Vector3d n = side == 0   ? Eigen::Vector3d(0, -1, 0)
                              : side == 1 ? Eigen::Vector3d(1, 0, 0)
                              : side == 2 ? Eigen::Vector3d(0, 1, 0)
                                          : Eigen::Vector3d(-1, 0, 0);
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
    if (v.x() > 85002 && v.x() < 85008 && v.y() > 447002 && v.y() < 447008 &&
        v.z() > 3) {
      ++above_centre;
      near_roof += std::abs(v.z() - 6) < 0.5;
    }
  }
  EXPECT_GT(above_centre, 10);
  EXPECT_GT(near_roof, above_centre * 9 / 10);
  EXPECT_THAT(PoissonSurface(pts, {}, 7),
              ::vantage::testing::StatusIs(absl::StatusCode::kInvalidArgument,
                                           ::testing::_));
}

// PCL has no cancel hook; the reconstruction runs in a child process the
// caller kills, so cancel returns within the 10 ms poll, and the child is
// reaped (no zombie, no CPU left burning).
TEST(PoissonSurface, CancelKillsTheReconstructionWithinMilliseconds) {
  std::mt19937_64 rng(3);
  std::uniform_real_distribution<double> u(0, 1);
  std::vector<Eigen::Vector3d> pts, nrm;
  for (int i = 0; i < 60000; ++i) {
    const double x = 100 * u(rng), y = 100 * u(rng);
    pts.emplace_back(x, y, std::sin(x / 7) * std::cos(y / 5));
    nrm.emplace_back(0, 0, 1);
  }
  CancelToken cancel;
  using Clock = std::chrono::steady_clock;
  Clock::time_point cancelled_at;
  std::thread t([&] {
    std::this_thread::sleep_for(std::chrono::milliseconds(200));
    cancelled_at = Clock::now();
    cancel.Cancel();
  });
  const auto r = PoissonSurface(pts, nrm, 11, cancel);  // seconds of work
  const auto done = Clock::now();
  t.join();
  EXPECT_THAT(r, ::vantage::testing::StatusIs(absl::StatusCode::kCancelled,
                                              ::testing::_));
  // A generous bound (sanitizers, load): cancel must not wait for the
  // reconstruction; the bench reports the real latency.
  EXPECT_LT(std::chrono::duration<double>(done - cancelled_at).count(), 3.0);
  // The child was waited for: no child of ours is left.
  EXPECT_EQ(::waitpid(-1, nullptr, WNOHANG), -1);
  EXPECT_EQ(errno, ECHILD);
  // And an uncancelled run still works after it.
  std::vector<Eigen::Vector3d> few(pts.begin(), pts.begin() + 4000),
      fn(nrm.begin(), nrm.begin() + 4000);
  EXPECT_TRUE(PoissonSurface(few, fn, 6).ok());
}

}  // namespace
}  // namespace vantage::pcl_adapter
