#include "core/ompl/ompl_planner.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include "core/routing/obstacle_avoidance.h"
#include "tests/support/status_matchers.h"

namespace vantage::ompl_planner {
namespace {

struct Box {
  Eigen::Vector3d lo, hi;
};

void AddBox(geometry::TriangleMesh* m, const Box& b) {
  const int base = static_cast<int>(m->vertices.size());
  for (int k = 0; k < 8; ++k) {
    m->vertices.emplace_back(k & 1 ? b.hi.x() : b.lo.x(), k & 2 ? b.hi.y() : b.lo.y(), k & 4 ? b.hi.z() : b.lo.z());
  }
  const int f[12][3] = {{0, 2, 1}, {1, 2, 3}, {4, 5, 6}, {5, 7, 6}, {0, 1, 4}, {1, 5, 4},
                        {2, 6, 3}, {3, 6, 7}, {0, 4, 2}, {2, 4, 6}, {1, 3, 5}, {3, 7, 5}};
  for (const auto& t : f) m->triangles.emplace_back(base + t[0], base + t[1], base + t[2]);
}

bool SegmentHitsBox(const Eigen::Vector3d& a, const Eigen::Vector3d& b, const Box& box) {
  double t0 = 0, t1 = 1;
  for (int k = 0; k < 3; ++k) {
    const double d = b[k] - a[k];
    if (std::abs(d) < 1e-12) {
      if (a[k] < box.lo[k] || a[k] > box.hi[k]) return false;
      continue;
    }
    double u = (box.lo[k] - a[k]) / d, v = (box.hi[k] - a[k]) / d;
    if (u > v) std::swap(u, v);
    t0 = std::max(t0, u);
    t1 = std::min(t1, v);
    if (t0 > t1) return false;
  }
  return true;
}

// Paper 000 sec. 2.5 acceptance: a tall building between two ROIs; the
// ray-scanning detour clears the inflated building and is within 10 % of
// the shortest clear path OMPL finds.
TEST(PlanClearPath, DetourIsWithinTenPercentOfOmpl) {
  const Box tower{{-5, -5, 0}, {25, 25, 65}};  // a 60 m tower inflated by 5 m
  geometry::TriangleMesh mesh;
  AddBox(&mesh, tower);
  AddBox(&mesh, {{-200, -200, -1}, {200, 200, 0}});  // ground slab
  auto rc = visibility::RayCaster::Create(mesh);
  ASSERT_OK(rc);
  const Eigen::Vector3d a(-50, 10, 30), b(70, 10, 30);
  OmplParams p;
  p.time_budget_s = 3.0;
  auto ompl = PlanClearPath(**rc, a, b, p, NeverCancelled());
  ASSERT_OK(ompl);
  ASSERT_EQ(ompl->outcome, PlanOutcome::kExact);
  for (size_t i = 1; i < ompl->points.size(); ++i) {
    EXPECT_FALSE(SegmentHitsBox(ompl->points[i - 1], ompl->points[i], tower));
  }
  auto detour = routing::FindDetour(**rc, a, b, routing::DetourParams(), NeverCancelled());
  ASSERT_OK(detour);
  ASSERT_EQ(detour->outcome, routing::DetourOutcome::kDetoured);
  for (size_t i = 1; i < detour->points.size(); ++i) {
    EXPECT_FALSE(SegmentHitsBox(detour->points[i - 1], detour->points[i], tower));
  }
  EXPECT_LE(detour->length_m, 1.10 * ompl->length_m) << "OMPL " << ompl->length_m;
  RecordProperty("ompl_length_m", std::to_string(ompl->length_m));
  RecordProperty("detour_length_m", std::to_string(detour->length_m));
}

TEST(PlanClearPath, ClearSegmentNeedsNoPlanning) {
  geometry::TriangleMesh mesh;
  AddBox(&mesh, {{0, 0, 0}, {10, 10, 10}});
  auto rc = visibility::RayCaster::Create(mesh);
  ASSERT_OK(rc);
  auto r = PlanClearPath(**rc, {-10, 0, 50}, {20, 0, 50}, OmplParams(), NeverCancelled());
  ASSERT_OK(r);
  EXPECT_EQ(r->outcome, PlanOutcome::kExact);
  EXPECT_EQ(r->points.size(), 2u);
}

}  // namespace
}  // namespace vantage::ompl_planner
