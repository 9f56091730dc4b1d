#include "core/repair/repair_pipeline.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <random>
#include <sstream>

#include "core/geometry/sampling.h"
#include "core/repair/tiling.h"
#include "tests/support/boxes.h"
#include "tests/support/boxes_cityjson.h"
#include "tests/support/status_matchers.h"

namespace vantage::repair {
namespace {

using ::vantage::testing::Box;
using ::vantage::testing::BoxesCityJson;
using ::vantage::testing::SegmentHitsBox;

// Two erroneous low roofs with a 60 m tower between them (ALS-like
// sample: roofs 12 pts/m^2, walls 3 pts/m^2, ground 2 pts/m^2; a 4 x 4 m
// patch of each low roof raised by 1.5 m, the planted errors).
struct TowerScene {
  io::CityModel model;
  geometry::PointCloud cloud;
};

TowerScene MakeTowerScene() {
  const Box west{{-60, 0, 0}, {-50, 10, 5}}, east{{70, 0, 0}, {80, 10, 5}},
      tower{{0, -10, 0}, {20, 20, 60}};
  std::istringstream in(BoxesCityJson({west, east, tower}));
  TowerScene out;
  out.model = *io::ReadCityJson(in);
  std::mt19937_64 rng(5);
  geometry::PointCloud& cloud = out.cloud;
  for (const auto& b : out.model.buildings) {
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
  return out;
}

// Paper 000 sec. 2.5 in the whole pipeline: two erroneous low roofs with a
// 60 m tower between them. The route between the two local networks must
// detour, and no leg of the mission may pass through the tower grown by
// most of the safety distance.
TEST(ViewpointsInFlyingOrder, SurveyWaypointsDroneByDroneSkippingOthers) {
  std::vector<viewpoints::Viewpoint> vps(4);
  for (int i = 0; i < 4; ++i) vps[i].cluster = 10 + i;
  const auto wp = [](mission::WaypointRole role, int source) {
    mission::MissionWaypoint w;
    w.role = role;
    w.source_index = source;
    return w;
  };
  mission::FleetMissions fleet;
  fleet.missions.resize(2);
  fleet.missions[0].waypoints = {wp(mission::WaypointRole::kTakeoff, -1),
                                 wp(mission::WaypointRole::kSurvey, 2),
                                 wp(mission::WaypointRole::kTransit, -1),
                                 wp(mission::WaypointRole::kSurvey, 0),
                                 wp(mission::WaypointRole::kReturn, -1)};
  fleet.missions[1].waypoints = {wp(mission::WaypointRole::kSurvey, 3),
                                 wp(mission::WaypointRole::kSurvey, 7),
                                 wp(mission::WaypointRole::kSurvey, 1)};
  const auto ordered = ViewpointsInFlyingOrder(fleet, vps);
  std::vector<int> clusters;
  for (const auto& v : ordered) clusters.push_back(v.cluster);
  // Index 7 is out of range: skipped, not read.
  EXPECT_THAT(clusters, ::testing::ElementsAre(12, 10, 13, 11));
  EXPECT_TRUE(ViewpointsInFlyingOrder({}, vps).empty());
}

TEST(RunRepair, MissionLegsClearATallBuildingBetweenTwoRois) {
  const Box tower{{0, -10, 0}, {20, 20, 60}};
  const TowerScene scene = MakeTowerScene();
  const io::CityModel* model = &scene.model;
  ASSERT_EQ(model->buildings.size(), 3u);
  const geometry::PointCloud& cloud = scene.cloud;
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

// The stages of RunRepair composed as a district job composes them
// (docs/district.md): detection once, each tile given its clusters and
// ROIs through its input JSON (no detection in the tile) and planned over
// a crop of the cloud, the tiles' JSON merged, the route over the obstacle
// surface alone. Same ROIs and clusters, the same viewpoint counts per
// cluster, a flight within 1 % of RunRepair's, and every flown leg above
// the launch climb clear of the untiled job's obstacle model.
TEST(RepairStages, TiledCompositionGivesTheUntiledResult) {
  const TowerScene scene = MakeTowerScene();
  RepairParams params;
  params.routing.max_iterations = 2000;
  NullProgressSink sink;
  auto whole = RunRepair(scene.model, scene.cloud, "LOCAL", params,
                         NeverCancelled(), sink);
  ASSERT_OK(whole);

  RepairResult res;
  ASSERT_OK(DetectAndCluster(scene.model, scene.cloud, "LOCAL", params,
                             NeverCancelled(), sink, &res));
  ASSERT_EQ(res.detection.rois.size(), whole->detection.rois.size());
  for (size_t i = 0; i < res.detection.rois.size(); ++i) {
    EXPECT_EQ(res.detection.rois[i].building_id,
              whole->detection.rois[i].building_id);
    EXPECT_EQ(res.detection.rois[i].polygon, whole->detection.rois[i].polygon);
  }
  ASSERT_EQ(res.clusters.size(), 2u);
  // 50 m tiles: the two low roofs are 120 m apart, one tile each, with
  // the default 60 m margin.
  auto tiles = AssignClustersToTiles(res.clusters, 50, 60);
  ASSERT_OK(tiles);
  ASSERT_EQ(tiles->size(), 2u);
  std::vector<TileViewpoints> outs;
  for (size_t i = 0; i < tiles->size(); ++i) {
    // What the tile sees: its input artifact and its crop, nothing else.
    auto input = MakeTileInput(static_cast<int>(i), (*tiles)[i], res.detection,
                               res.clusters);
    ASSERT_OK(input);
    auto parsed = TileInputFromJson(TileInputToJson(*input));
    ASSERT_OK(parsed);
    detect::DetectionResult detection;
    std::vector<detect::RoiCluster> clusters;
    ExpandTileInput(*parsed, &detection, &clusters);
    const TileWork& t = parsed->work;
    const geometry::PointCloud crop =
        CropCloud(scene.cloud, t.crop_min, t.crop_max);
    ASSERT_LT(crop.size(), scene.cloud.size());
    auto surface = BuildSceneSurface(
        crop, params.surface, params.safety_distance_m, NeverCancelled(), sink);
    ASSERT_OK(surface);
    auto scene_rc = visibility::RayCaster::Create(surface->scene);
    auto dilated_rc = visibility::RayCaster::Create(surface->dilated);
    ASSERT_OK(scene_rc);
    ASSERT_OK(dilated_rc);
    TileViewpoints tv;
    tv.tile = static_cast<int>(i);
    tv.clusters = t.clusters;
    auto plan = PlanClusterViewpoints(crop, *surface, **scene_rc, **dilated_rc,
                                      detection, clusters, t.clusters, params,
                                      NeverCancelled(), sink);
    ASSERT_OK(plan);
    tv.plan = *plan;
    auto back = TileViewpointsFromJson(TileViewpointsToJson(tv));
    ASSERT_OK(back);
    outs.push_back(*back);
    // An index outside the cluster list is refused.
    EXPECT_THAT(
        PlanClusterViewpoints(crop, *surface, **scene_rc, **dilated_rc,
                              detection, clusters, {2}, params,
                              NeverCancelled(), sink),
        ::vantage::testing::StatusIs(absl::StatusCode::kInvalidArgument,
                                     ::testing::HasSubstr("cluster 2")));
  }
  auto merged = MergeTileViewpoints(2, {outs[1], outs[0]});
  ASSERT_OK(merged);
  ASSERT_EQ(merged->table.size(), whole->table.size());
  for (size_t c = 0; c < merged->table.size(); ++c) {
    EXPECT_EQ(merged->table[c].rois, whole->table[c].rois) << c;
    EXPECT_EQ(merged->table[c].viewpoints, whole->table[c].viewpoints) << c;
    EXPECT_EQ(merged->table[c].overlap, whole->table[c].overlap) << c;
    EXPECT_NEAR(merged->table[c].flying_height_m,
                whole->table[c].flying_height_m, 1e-9);
  }
  EXPECT_EQ(merged->viewpoints.size(), whole->viewpoints.size());
  // The fan-in's obstacle model: the obstacle surface alone.
  auto obstacles =
      BuildObstacleSurface(scene.cloud, params.surface,
                           params.safety_distance_m, NeverCancelled(), sink);
  ASSERT_OK(obstacles);
  auto obstacles_rc = visibility::RayCaster::Create(*obstacles);
  ASSERT_OK(obstacles_rc);
  auto fleet =
      RouteViewpoints(scene.cloud, **obstacles_rc, "LOCAL", merged->viewpoints,
                      params, NeverCancelled(), sink);
  ASSERT_OK(fleet);
  EXPECT_NEAR(fleet->total_length_m, whole->flight_length_m,
              0.01 * whole->flight_length_m);
  EXPECT_GE(fleet->colliding_legs, 1);  // the tower is between the tiles
  // Against the untiled job's obstacle model (its whole scene surface's
  // dilation): every leg that does not start or end on the ground (the
  // launch and landing legs stand in the safety distance by design) is
  // clear, and the detour around the tower is flown.
  auto full =
      BuildSceneSurface(scene.cloud, params.surface, params.safety_distance_m,
                        NeverCancelled(), sink);
  ASSERT_OK(full);
  auto untiled_rc = visibility::RayCaster::Create(full->dilated);
  ASSERT_OK(untiled_rc);
  int checked = 0;
  for (const auto& m : fleet->missions) {
    const auto& w = m.waypoints;
    for (size_t i = 1; i < w.size(); ++i) {
      if (w[i - 1].role == mission::WaypointRole::kTakeoff ||
          w[i].role == mission::WaypointRole::kTakeoff ||
          w[i - 1].role == mission::WaypointRole::kReturn ||
          w[i].role == mission::WaypointRole::kReturn)
        continue;
      ++checked;
      EXPECT_TRUE((*untiled_rc)->Clear(w[i - 1].position, w[i].position))
          << "leg into waypoint " << i << ": " << w[i - 1].position.transpose()
          << " -> " << w[i].position.transpose();
    }
  }
  EXPECT_GT(checked, 10);
}

}  // namespace
}  // namespace vantage::repair
