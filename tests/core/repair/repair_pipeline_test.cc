#include "core/repair/repair_pipeline.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <random>
#include <sstream>

#include "core/geometry/sampling.h"
#include "tests/support/boxes.h"
#include "tests/support/status_matchers.h"

namespace vantage::repair {
namespace {

using ::vantage::testing::Box;
using ::vantage::testing::SegmentHitsBox;

// A CityJSON document of box-shaped LoD2 buildings with semantics.
std::string BoxesCityJson(const std::vector<Box>& boxes) {
  std::ostringstream v, o;
  int base = 0;
  for (size_t i = 0; i < boxes.size(); ++i) {
    const Box& b = boxes[i];
    for (int k = 0; k < 8; ++k) {
      const double x =
          (k == 1 || k == 2 || k == 5 || k == 6) ? b.hi.x() : b.lo.x();
      const double y =
          (k == 2 || k == 3 || k == 6 || k == 7) ? b.hi.y() : b.lo.y();
      const double z = k >= 4 ? b.hi.z() : b.lo.z();
      v << (base + k ? "," : "") << "[" << x << "," << y << "," << z << "]";
    }
    const auto q = [&](int a, int c, int d, int e) {
      std::ostringstream s;
      s << "[[" << base + a << "," << base + c << "," << base + d << ","
        << base + e << "]]";
      return s.str();
    };
    o << (i ? "," : "") << "\"b" << i
      << "\":{\"type\":\"Building\",\"geometry\":[{\"type\":\"Solid\",\"lod\":"
         "\"2.2\","
      << "\"boundaries\":[[" << q(0, 3, 2, 1) << "," << q(4, 5, 6, 7) << ","
      << q(0, 1, 5, 4) << "," << q(1, 2, 6, 5) << "," << q(2, 3, 7, 6) << ","
      << q(3, 0, 4, 7) << "]],"
      << "\"semantics\":{\"surfaces\":[{\"type\":\"GroundSurface\"},{\"type\":"
         "\"RoofSurface\"},"
      << "{\"type\":\"WallSurface\"}],\"values\":[[0,1,2,2,2,2]]}}]}";
    base += 8;
  }
  return "{\"type\":\"CityJSON\",\"version\":\"2.0\",\"vertices\":[" + v.str() +
         "],\"CityObjects\":{" + o.str() + "}}";
}

// Paper 000 sec. 2.5 in the whole pipeline: two erroneous low roofs with a
// 60 m tower between them. The route between the two local networks must
// detour, and no leg of the mission may pass through the tower grown by
// most of the safety distance.
TEST(RunRepair, MissionLegsClearATallBuildingBetweenTwoRois) {
  const Box west{{-60, 0, 0}, {-50, 10, 5}}, east{{70, 0, 0}, {80, 10, 5}},
      tower{{0, -10, 0}, {20, 20, 60}};
  std::istringstream in(BoxesCityJson({west, east, tower}));
  auto model = io::ReadCityJson(in);
  ASSERT_OK(model);
  ASSERT_EQ(model->buildings.size(), 3u);
  // ALS-like sample: roofs 12 pts/m^2, walls 3 pts/m^2, ground 2 pts/m^2;
  // a 4 x 4 m patch of each low roof raised by 1.5 m (the planted errors).
  std::mt19937_64 rng(5);
  geometry::PointCloud cloud;
  for (const auto& b : model->buildings) {
    std::vector<bool> roof(b.mesh.triangles.size()),
        wall(b.mesh.triangles.size());
    for (size_t t = 0; t < roof.size(); ++t) {
      const auto type =
          b.faces[static_cast<size_t>(b.face_of_triangle[t])].type;
      roof[t] = type == io::SurfaceType::kRoof;
      wall[t] = type == io::SurfaceType::kWall;
    }
    const Eigen::Vector2d c = 0.5 * (b.bbox.min + b.bbox.max).head<2>();
    for (auto p : geometry::SampleTriangles(b.mesh, roof, 12.0, 0.03, rng)) {
      if (b.bbox.max.z() < 10 && (p.head<2>() - c).cwiseAbs().maxCoeff() < 2.0)
        p.z() += 1.5;
      cloud.Add(p, 6);
    }
    for (const auto& p :
         geometry::SampleTriangles(b.mesh, wall, 3.0, 0.03, rng))
      cloud.Add(p, 6);
  }
  std::uniform_real_distribution<double> ux(-100, 120), uy(-40, 50);
  for (int k = 0; k < 2 * 220 * 90; ++k) {
    const Eigen::Vector3d p(ux(rng), uy(rng), 0);
    bool inside = false;
    for (const Box& b : {west, east, tower}) {
      inside |= p.x() > b.lo.x() && p.x() < b.hi.x() && p.y() > b.lo.y() &&
                p.y() < b.hi.y();
    }
    if (!inside) cloud.Add(p, 2);
  }
  RepairParams params;
  params.surface.poisson_depth = 8;
  params.safety_distance_m = 5;
  params.routing.max_iterations = 2000;  // reproducible, not the 5 s budget
  NullProgressSink sink;
  auto r = RunRepair(*model, cloud, "LOCAL", params, NeverCancelled(), sink);
  ASSERT_OK(r);
  EXPECT_EQ(r->detection.rois.size(), 2u);
  EXPECT_EQ(r->clusters.size(), 2u);
  EXPECT_GE(r->fleet.colliding_legs,
            1);  // the straight legs cross the tower
  EXPECT_GE(r->fleet.obstacle_stats.detours, 1);
  ASSERT_EQ(r->fleet.missions.size(), 1u);
  const Box grown{tower.lo - Eigen::Vector3d(3, 3, 0),
                  tower.hi + Eigen::Vector3d(3, 3, 3)};
  const auto& w = r->fleet.missions[0].waypoints;
  ASSERT_GT(w.size(), 4u);
  // Takeoff on open ground, landing there: every leg of the flight.
  EXPECT_EQ(w.front().role, mission::WaypointRole::kTakeoff);
  EXPECT_EQ(w.back().role, mission::WaypointRole::kReturn);
  EXPECT_EQ(w.front().position, w.back().position);
  for (size_t i = 1; i < w.size(); ++i) {
    const auto& a = w[(i + w.size() - 1) % w.size()].position;
    const auto& b = w[i % w.size()].position;
    EXPECT_FALSE(SegmentHitsBox(a, b, grown))
        << "leg into waypoint " << i % w.size() << ": " << a.transpose()
        << " -> " << b.transpose() << " role "
        << static_cast<int>(w[i % w.size()].role);
  }
  EXPECT_NEAR(r->flight_length_m, r->fleet.total_length_m, 1e-9);

  // The same on the paper's Poisson surface.
  {
    RepairParams pp = params;
    pp.surface.method = SurfaceParams::Method::kPoisson;
    auto q = RunRepair(*model, cloud, "LOCAL", pp, NeverCancelled(), sink);
    ASSERT_OK(q);
    EXPECT_GE(q->fleet.colliding_legs, 1);
    const auto& qw = q->fleet.missions[0].waypoints;
    for (size_t i = 1; i < qw.size(); ++i) {
      EXPECT_FALSE(SegmentHitsBox(qw[(i + qw.size() - 1) % qw.size()].position,
                                  qw[i % qw.size()].position, grown))
          << "Poisson-surface leg into waypoint " << i % qw.size();
    }
  }

  // The same with OMPL RRT* as the detour planner.
  params.detour_method = repair::RepairParams::DetourMethod::kOmpl;
  params.ompl_time_budget_s = 1.0;
  auto o = RunRepair(*model, cloud, "LOCAL", params, NeverCancelled(), sink);
  ASSERT_OK(o);
  EXPECT_GE(o->fleet.colliding_legs, 1);
  const auto& ow = o->fleet.missions[0].waypoints;
  for (size_t i = 1; i < ow.size(); ++i) {
    EXPECT_FALSE(SegmentHitsBox(ow[(i + ow.size() - 1) % ow.size()].position,
                                ow[i % ow.size()].position, grown))
        << "OMPL leg into waypoint " << i % ow.size();
  }
  RecordProperty("rayscan_flight_m", std::to_string(r->flight_length_m));
  RecordProperty("ompl_flight_m", std::to_string(o->flight_length_m));
}

}  // namespace
}  // namespace vantage::repair
