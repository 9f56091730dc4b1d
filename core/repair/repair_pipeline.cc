#include "core/repair/repair_pipeline.h"

#include <algorithm>
#include <array>
#include <chrono>
#include <cmath>
#include <functional>
#include <limits>
#include <map>
#include <nlohmann/json.hpp>
#include <numeric>
#include <random>

#include "core/common/status_macros.h"
#include "core/common/strings.h"
#include "core/geo/crs_transformer.h"
#include "core/geo/planning_frame.h"
#include "core/geometry/grid_index.h"
#include "core/ompl_planner/ompl_planner.h"
#include "core/repair/rois_geojson.h"
#include "core/visibility/ray_caster.h"
#include "core/visibility/surface_samples.h"
#include "core/visibility/visibility_rate.h"

namespace vantage::repair {

namespace {

using Clock = std::chrono::steady_clock;

double Seconds(Clock::time_point t0) {
  return std::chrono::duration<double>(Clock::now() - t0).count();
}

bool InAnyRoi(const std::vector<const std::vector<geometry::Ring2>*>& regions,
              const Eigen::Vector2d& p) {
  for (const auto* r : regions) {
    if (geometry::Contains(*r, p)) return true;
  }
  return false;
}

std::string ViewpointsJson(const std::vector<viewpoints::Viewpoint>& vps) {
  nlohmann::json arr = nlohmann::json::array();
  for (const auto& v : vps) {
    arr.push_back({{"x", v.position.x()},
                   {"y", v.position.y()},
                   {"z", v.position.z()},
                   {"cluster", v.cluster},
                   {"kept_for_inclined_roof", v.kept_for_inclined_roof}});
  }
  return nlohmann::json{{"viewpoints", arr}}.dump();
}

}  // namespace

void RepairParams::CheckCrossFields(params::ValidateVisitor& v) const {
  // The nested structs' own cross-field rules (the visit covers ranges).
  densify.CheckCrossFields(v);
  inclined.CheckCrossFields(v);
  routing.CheckCrossFields(v);
  ga.CheckCrossFields(v);
  if (!(network.min_relative_height_m > safety_distance_m)) {
    v.Fail("min_relative_height_m", "must exceed safety_distance_m");
  }
  // A tile smaller than a cluster's network would make every sub-job crop
  // most of its neighbours' data (docs/district.md).
  if (tiling.tile_size_m != 0 && tiling.tile_size_m < 20) {
    v.Fail("tile_size_m", "must be 0 (one process) or at least 20");
  }
}

absl::Status DetectAndCluster(const io::CityModel& model,
                              const geometry::PointCloud& cloud,
                              const std::string& crs,
                              const RepairParams& params,
                              const CancelToken& cancel, ProgressSink& progress,
                              RepairResult* res) {
  RETURN_IF_ERROR(params.Validate());
  if (model.buildings.empty())
    return absl::InvalidArgumentError("the city model has no buildings");
  if (cloud.size() < 100)
    return absl::InvalidArgumentError(
        "the point cloud has fewer than 100 points");
  auto stage = Clock::now();
  // 2.1 error detection and clustering.
  ASSIGN_OR_RETURN(res->detection,
                   detect::DetectModelErrors(model, cloud, params.detection,
                                             cancel, progress));
  res->stage_seconds.emplace_back("detect", Seconds(stage));
  stage = Clock::now();
  if (res->detection.rois.empty()) {
    return absl::FailedPreconditionError(
        "no model errors found: nothing to fly (the model matches its LiDAR)");
  }
  progress.Report("cluster", 0.0, StrCat(res->detection.rois.size(), " ROIs"));
  ASSIGN_OR_RETURN(res->clusters,
                   detect::ClusterRois(res->detection.rois, params.clustering));
  progress.Report("cluster", 1.0, StrCat(res->clusters.size(), " clusters"));
  ASSIGN_OR_RETURN(const std::string rois_geojson, RoisEventGeoJson(*res, crs));
  progress.Intermediate("rois", rois_geojson);
  res->stage_seconds.emplace_back("cluster", Seconds(stage));
  if (cancel.IsCancelled()) return absl::CancelledError("cancelled");
  return absl::OkStatus();
}

absl::StatusOr<ViewpointPlan> PlanClusterViewpoints(
    const geometry::PointCloud& cloud, const SceneSurface& surface,
    const visibility::RayCaster& scene_rc,
    const visibility::RayCaster& dilated_rc,
    const detect::DetectionResult& detection,
    const std::vector<detect::RoiCluster>& clusters,
    const std::vector<int>& which, const RepairParams& params,
    const CancelToken& cancel, ProgressSink& progress) {
  for (const int c : which) {
    if (c < 0 || static_cast<size_t>(c) >= clusters.size())
      return absl::InvalidArgumentError(
          StrCat("cluster ", c, " is not one of the ", clusters.size()));
  }
  ViewpointPlan out;
  const geometry::TriangleMesh& scene = surface.scene;
  const PointNormals& normals = surface.normals;
  // 2.2 + 2.3 per cluster: network, inclined-roof retention, densification.
  // Surface samples are drawn once over the whole scene and both they and
  // the LiDAR points are bucketed, so each cluster touches only its own box
  // (linear in the number of clusters, not quadratic).
  std::mt19937_64 rng(params.routing.seed);
  const std::vector<visibility::SurfacePoint> all_samples =
      visibility::SampleSurface(scene, {}, params.surface_density, rng);
  std::vector<Eigen::Vector3d> sample_pos;
  sample_pos.reserve(all_samples.size());
  for (const auto& s : all_samples) sample_pos.push_back(s.position);
  const geometry::GridIndex2 sample_index(sample_pos, 8.0);
  const geometry::GridIndex2 point_index(cloud.points, 8.0);
  // Roof classes for the inclined-roof cells; all points when the cloud has
  // none of them (PLY/PCD clouds carry no classes).
  std::array<bool, 256> roof_class{};
  for (const uint8_t c : params.inclined.point_classes) roof_class[c] = true;
  bool any_roof_class = false;
  for (const uint8_t c : cloud.classification) {
    if (roof_class[c]) {
      any_roof_class = true;
      break;
    }
  }
  for (size_t wi = 0; wi < which.size(); ++wi) {
    const size_t ci = static_cast<size_t>(which[wi]);
    if (cancel.IsCancelled()) return absl::CancelledError("cancelled");
    progress.Report(
        "viewpoints",
        static_cast<double>(wi) / static_cast<double>(which.size()),
        StrCat("cluster ", ci + 1, " (", wi + 1, " of ", which.size(), ")"));
    const detect::RoiCluster& cl = clusters[ci];
    std::vector<const std::vector<geometry::Ring2>*> regions;
    for (const int m : cl.members)
      regions.push_back(
          &detection.rois[static_cast<size_t>(m)].buffered_polygon);
    const auto in_cluster = [&](const Eigen::Vector3d& p) {
      const Eigen::Vector2d q = p.head<2>();
      if ((q.array() < cl.min.array()).any() ||
          (q.array() > cl.max.array()).any())
        return false;
      return InAnyRoi(regions, q);
    };
    // Roof returns (building / unclassified by default) in the cluster's
    // region -> oriented 1 x 1 m cells; vegetation and walls in the buffer
    // would make spurious steep cells. The highest non-ground, non-noise
    // return in the cluster's box goes into the height rule: an error that
    // is itself a tall structure must raise the flight.
    std::vector<Eigen::Vector3d> rp, rn;
    std::vector<uint8_t> rc;
    std::array<double, 3> top3;
    top3.fill(-std::numeric_limits<double>::infinity());
    point_index.ForEachNear(cl.min, cl.max, [&](uint32_t i) {
      const Eigen::Vector3d& p = cloud.points[i];
      const uint8_t cls = i < cloud.classification.size()
                              ? cloud.classification[i]
                              : geometry::kClassUnclassified;
      if ((p.head<2>().array() >= cl.min.array()).all() &&
          (p.head<2>().array() <= cl.max.array()).all() &&
          cls != geometry::kClassGround && cls != geometry::kClassLowNoise &&
          cls != geometry::kClassHighNoise) {
        // The third-highest return: one unflagged bird or wire return does
        // not set the height (real obstacles are in the inflated scene).
        if (p.z() > top3[2]) {
          top3[2] = p.z();
          std::sort(top3.begin(), top3.end(), std::greater<>());
        }
      }
      if (any_roof_class && !roof_class[cls]) return;
      if (!in_cluster(p)) return;
      rp.push_back(p);
      rn.push_back(normals.At(i));
      rc.push_back(cls);
    });
    if (!any_roof_class) rc.clear();
    const double data_top = std::isfinite(top3[2]) ? top3[2] : top3[0];
    const auto cells = viewpoints::OrientCells(rp, rn, rc, {}, params.inclined);
    // Surface samples of the scene mesh in the region.
    std::vector<visibility::SurfacePoint> samples;
    sample_index.ForEachNear(cl.min, cl.max, [&](uint32_t i) {
      if (in_cluster(all_samples[i].position))
        samples.push_back(all_samples[i]);
    });
    // Sec. 3: the flying height is fixed per cluster; densification only
    // shortens the baseline.
    ASSIGN_OR_RETURN(const viewpoints::ClusterHeight height,
                     viewpoints::ChooseClusterHeight(
                         cl, params.camera, params.network,
                         params.densify.start_overlap, data_top));
    // The network that would be flown at `overlap`: viewpoints under or
    // inside the inflated scene (a canopy, a crane) cannot be flown to, so
    // they are dropped before the visibility test decides densification
    // and before Table 1 is filled.
    const auto network_at = [&](double overlap)
        -> absl::StatusOr<std::pair<viewpoints::ClusterNetwork,
                                    visibility::VisibilityReport>> {
      ASSIGN_OR_RETURN(
          auto net, viewpoints::PlanNadirNetwork(
                        static_cast<int>(ci), cl, detection.rois, params.camera,
                        params.network, height, overlap));
      const auto kept = viewpoints::RetainInclinedRoofViewpoints(
          net.removed, cells, params.inclined);
      net.viewpoints.insert(net.viewpoints.end(), kept.begin(), kept.end());
      std::vector<viewpoints::Viewpoint> flyable;
      for (const auto& v : net.viewpoints) {
        if (dilated_rc.Clear(
                v.position,
                v.position + Eigen::Vector3d(0, 0, params.clearance_ray_m)))
          flyable.push_back(v);
        else
          ++net.unflyable;
      }
      net.viewpoints = std::move(flyable);
      ASSIGN_OR_RETURN(auto rep, visibility::EvaluateVisibility(
                                     scene_rc, samples, net.viewpoints,
                                     params.camera, params.visibility, cancel));
      return std::make_pair(std::move(net), std::move(rep));
    };
    ASSIGN_OR_RETURN(auto dens,
                     viewpoints::Densify(network_at, params.densify, cancel));
    out.unsafe_viewpoints_removed += dens.network.unflyable;
    ClusterRow row;
    row.cluster = static_cast<int>(ci);
    row.rois = cl.members;
    row.relative_height_m = dens.network.relative_height_m;
    row.flying_height_m = dens.network.flying_height_m;
    row.top_m = height.top_m;
    row.overlap = dens.network.overlap;
    row.gsd_m = dens.network.gsd_m;
    row.gsd_met = height.gsd_met;
    row.viewpoints = static_cast<int>(dens.network.viewpoints.size());
    row.unsafe_viewpoints_removed = dens.network.unflyable;
    for (const auto& v : dens.network.viewpoints)
      row.kept_for_inclined_roofs += v.kept_for_inclined_roof;
    row.eligible_points = dens.visibility.eligible;
    row.seen_points = dens.visibility.seen_enough;
    row.visibility_rate = dens.visibility.rate;
    row.steps = dens.steps;
    out.table.push_back(row);
    out.viewpoints.insert(out.viewpoints.end(), dens.network.viewpoints.begin(),
                          dens.network.viewpoints.end());
  }
  return out;
}

absl::StatusOr<mission::FleetMissions> RouteViewpoints(
    const geometry::PointCloud& cloud, const visibility::RayCaster& dilated_rc,
    const std::string& crs, const std::vector<viewpoints::Viewpoint>& vps,
    const RepairParams& params, const CancelToken& cancel,
    ProgressSink& progress) {
  // 2.4 routing and 2.5 obstacle avoidance, for one drone or a fleet: the
  // one path of every job that flies (core/mission/fleet_missions.h).
  // Rayscan detours are priced into the solver's matrix lazily; OMPL paths
  // replace colliding legs after routing.
  mission::FleetMissionRequest req;
  req.routing = params.routing;
  req.flight = params.flight;
  req.deconfliction = params.deconfliction;
  req.ga = params.ga;
  for (size_t i = 0; i < vps.size(); ++i) {
    mission::FleetStop st;
    st.position = vps[i].position;
    st.heading_rad = 0.0;  // nadir photos keep the image rows east-west
    st.gimbal_pitch_rad = -M_PI / 2;
    st.source_index = static_cast<int>(i);
    req.stops.push_back(st);
  }
  req.obstacles = &dilated_rc;
  req.detour = params.detour;
  if (params.detour_method == RepairParams::DetourMethod::kOmpl) {
    ompl_planner::OmplParams op;
    op.time_budget_s = params.ompl_time_budget_s;
    op.seed = params.routing.seed;
    req.post_leg_planner = [&, op](const Eigen::Vector3d& a,
                                   const Eigen::Vector3d& b)
        -> absl::StatusOr<std::vector<Eigen::Vector3d>> {
      ASSIGN_OR_RETURN(const auto leg, ompl_planner::PlanClearPath(
                                           dilated_rc, a, b, op, cancel));
      if (leg.outcome != ompl_planner::PlanOutcome::kExact) {
        return absl::FailedPreconditionError(
            "a leg cannot be routed around the inflated scene (RRT* found "
            "no path in its budget)");
      }
      return leg.points;
    };
  }
  // Homes without a takeoff param: open ground near the first viewpoint
  // (the lowest LiDAR returns in 2 m cells within 50 m, ground class when
  // the cloud has it, never noise; PlanFleetMissions takes the nearest with
  // a clear climb column).
  req.ground_near = [&](double x, double y) {
    constexpr double kR = 50.0, kCell = 2.0;
    constexpr int kN = static_cast<int>(2 * kR / kCell);
    bool has_ground = false;
    for (const uint8_t c : cloud.classification) has_ground |= c == 2;
    std::vector<double> low(static_cast<size_t>(kN * kN),
                            std::numeric_limits<double>::infinity());
    std::vector<Eigen::Vector3d> at(low.size());
    for (size_t i = 0; i < cloud.points.size(); ++i) {
      const uint8_t c =
          i < cloud.classification.size() ? cloud.classification[i] : 0;
      if (IsNoiseClass(c) || (has_ground && c != 2)) continue;
      const Eigen::Vector3d& p = cloud.points[i];
      const int cx = static_cast<int>(std::floor((p.x() - x + kR) / kCell));
      const int cy = static_cast<int>(std::floor((p.y() - y + kR) / kCell));
      if (cx < 0 || cy < 0 || cx >= kN || cy >= kN) continue;
      const size_t k = static_cast<size_t>(cy * kN + cx);
      if (p.z() < low[k]) {
        low[k] = p.z();
        at[k] = p;
      }
    }
    double floor = std::numeric_limits<double>::infinity();
    for (const double z : low) floor = std::min(floor, z);
    std::vector<Eigen::Vector3d> out;
    for (size_t k = 0; k < low.size(); ++k) {
      if (low[k] <= floor + 1.0) out.push_back(at[k]);
    }
    std::sort(out.begin(), out.end(), [&](const auto& a, const auto& b) {
      return std::hypot(a.x() - x, a.y() - y) <
             std::hypot(b.x() - x, b.y() - y);
    });
    return out;
  };
  req.safety_distance_m = params.safety_distance_m;
  ASSIGN_OR_RETURN(const geo::PlanningFrame frame,
                   geo::PlanningFrameFor(crs, {}));
  if (frame.reprojected) {
    return absl::InvalidArgumentError(
        StrCat("repair needs a projected CRS; the city model's is ",
               geo::DescribeCrs(crs)));
  }
  req.crs = crs;
  req.to_wgs84 = frame.to_wgs84.get();
  req.heights = frame.heights.get();
  req.grid_north = frame.grid_north.get();
  return mission::PlanFleetMissions(req, cancel, progress);
}

absl::StatusOr<RepairResult> RunRepair(const io::CityModel& model,
                                       const geometry::PointCloud& cloud,
                                       const std::string& crs,
                                       const RepairParams& params,
                                       const CancelToken& cancel,
                                       ProgressSink& progress) {
  RepairResult res;
  RETURN_IF_ERROR(
      DetectAndCluster(model, cloud, crs, params, cancel, progress, &res));
  auto stage = Clock::now();
  const auto end_stage = [&](const char* name) {
    res.stage_seconds.emplace_back(name, Seconds(stage));
    stage = Clock::now();
  };
  // Scene surface (2.3) and its dilation for collision checks (2.5).
  ASSIGN_OR_RETURN(
      const SceneSurface surface,
      BuildSceneSurface(cloud, params.surface, params.safety_distance_m, cancel,
                        progress));
  const geometry::TriangleMesh& scene = surface.scene;
  const geometry::TriangleMesh& dilated = surface.dilated;
  // Embree's BVH builds are not cancellable from here (seconds for the
  // millions of triangles of a km^2): check between them.
  ASSIGN_OR_RETURN(auto scene_rc, visibility::RayCaster::Create(scene));
  if (cancel.IsCancelled()) return absl::CancelledError("cancelled");
  ASSIGN_OR_RETURN(auto dilated_rc, visibility::RayCaster::Create(dilated));
  if (cancel.IsCancelled()) return absl::CancelledError("cancelled");
  progress.Report(
      "surface", 1.0,
      StrCat(scene.triangles.size(), " scene + ", dilated.triangles.size(),
             " obstacle triangles, dilated by ", params.safety_distance_m,
             " m"));
  end_stage("surface");

  std::vector<int> all(res.clusters.size());
  std::iota(all.begin(), all.end(), 0);
  ASSIGN_OR_RETURN(ViewpointPlan plan,
                   PlanClusterViewpoints(cloud, surface, *scene_rc, *dilated_rc,
                                         res.detection, res.clusters, all,
                                         params, cancel, progress));
  res.table = std::move(plan.table);
  res.viewpoints = std::move(plan.viewpoints);
  res.unsafe_viewpoints_removed = plan.unsafe_viewpoints_removed;
  progress.Report("viewpoints", 1.0,
                  StrCat(res.viewpoints.size(), " viewpoints"));
  progress.Intermediate("viewpoints", ViewpointsJson(res.viewpoints));
  end_stage("viewpoints");
  if (res.viewpoints.empty())
    return absl::FailedPreconditionError(
        "every viewpoint is inside the inflated scene");

  ASSIGN_OR_RETURN(res.fleet,
                   RouteViewpoints(cloud, *dilated_rc, crs, res.viewpoints,
                                   params, cancel, progress));
  end_stage("route");
  res.flight_length_m = res.fleet.total_length_m;
  res.viewpoints = ViewpointsInFlyingOrder(res.fleet, res.viewpoints);
  return res;
}

std::vector<viewpoints::Viewpoint> ViewpointsInFlyingOrder(
    const mission::FleetMissions& fleet,
    const std::vector<viewpoints::Viewpoint>& vps) {
  std::vector<viewpoints::Viewpoint> ordered;
  for (const auto& m : fleet.missions) {
    for (const auto& w : m.waypoints) {
      if (w.role == mission::WaypointRole::kSurvey && w.source_index >= 0 &&
          static_cast<size_t>(w.source_index) < vps.size())
        ordered.push_back(vps[static_cast<size_t>(w.source_index)]);
    }
  }
  return ordered;
}

}  // namespace vantage::repair
