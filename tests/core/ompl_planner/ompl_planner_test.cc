#include "core/ompl_planner/ompl_planner.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include "core/routing/obstacle_avoidance.h"
#include "tests/support/boxes.h"
#include "tests/support/status_matchers.h"

namespace vantage::ompl_planner {
namespace {

using ::vantage::testing::AddBox;
using ::vantage::testing::Box;
using ::vantage::testing::SegmentHitsBox;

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
  auto detour = routing::FindDetour(**rc, a, b, routing::DetourParams(),
                                    NeverCancelled());
  ASSERT_OK(detour);
  ASSERT_EQ(detour->outcome, routing::DetourOutcome::kDetoured);
  for (size_t i = 1; i < detour->points.size(); ++i) {
    EXPECT_FALSE(
        SegmentHitsBox(detour->points[i - 1], detour->points[i], tower));
  }
  EXPECT_LE(detour->length_m, 1.10 * ompl->length_m)
      << "OMPL " << ompl->length_m;
  RecordProperty("ompl_length_m", std::to_string(ompl->length_m));
  RecordProperty("detour_length_m", std::to_string(detour->length_m));
}

TEST(PlanClearPath, ClearSegmentNeedsNoPlanning) {
  geometry::TriangleMesh mesh;
  AddBox(&mesh, {{0, 0, 0}, {10, 10, 10}});
  auto rc = visibility::RayCaster::Create(mesh);
  ASSERT_OK(rc);
  auto r = PlanClearPath(**rc, {-10, 0, 50}, {20, 0, 50}, OmplParams(),
                         NeverCancelled());
  ASSERT_OK(r);
  EXPECT_EQ(r->outcome, PlanOutcome::kExact);
  EXPECT_EQ(r->points.size(), 2u);
}

}  // namespace
}  // namespace vantage::ompl_planner
