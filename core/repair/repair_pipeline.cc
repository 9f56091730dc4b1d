#include "core/repair/repair_pipeline.h"

#include <algorithm>
#include <array>
#include <chrono>
#include <cmath>
#include <functional>
#include <limits>
#include <map>
#include <nlohmann/json.hpp>
#include <random>

#include "core/common/status_macros.h"
#include "core/common/strings.h"
#include "core/geo/crs_transformer.h"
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
  tsp.CheckCrossFields(v);
  ga.CheckCrossFields(v);
  if (!(network.min_relative_height_m > safety_distance_m)) {
    v.Fail("min_relative_height_m", "must exceed safety_distance_m");
  }
}

absl::StatusOr<RepairResult> RunRepair(const io::CityModel& model,
                                       const geometry::PointCloud& cloud,
                                       const std::string& crs,
                                       const RepairParams& params,
                                       const CancelToken& cancel,
                                       ProgressSink& progress) {
  RETURN_IF_ERROR(params.Validate());
  if (model.buildings.empty())
    return absl::InvalidArgumentError("the city model has no buildings");
  if (cloud.size() < 100)
    return absl::InvalidArgumentError(
        "the point cloud has fewer than 100 points");
  RepairResult res;
  auto stage = Clock::now();
  const auto end_stage = [&](const char* name) {
    res.stage_seconds.emplace_back(name, Seconds(stage));
    stage = Clock::now();
  };

  // 2.1 error detection and clustering.
  ASSIGN_OR_RETURN(res.detection,
                   detect::DetectModelErrors(model, cloud, params.detection,
                                             cancel, progress));
  end_stage("detect");
  if (res.detection.rois.empty()) {
    return absl::FailedPreconditionError(
        "no model errors found: nothing to fly (the model matches its LiDAR)");
  }
  progress.Report("cluster", 0.0, StrCat(res.detection.rois.size(), " ROIs"));
  ASSIGN_OR_RETURN(res.clusters,
                   detect::ClusterRois(res.detection.rois, params.clustering));
  progress.Report("cluster", 1.0, StrCat(res.clusters.size(), " clusters"));
  ASSIGN_OR_RETURN(const std::string rois_geojson, RoisEventGeoJson(res, crs));
  progress.Intermediate("rois", rois_geojson);
  end_stage("cluster");
  if (cancel.IsCancelled()) return absl::CancelledError("cancelled");

  // Scene surface (2.3) and its dilation for collision checks (2.5).
  ASSIGN_OR_RETURN(
      const SceneSurface surface,
      BuildSceneSurface(cloud, params.surface, params.safety_distance_m, cancel,
                        progress));
  const geometry::TriangleMesh& scene = surface.scene;
  const geometry::TriangleMesh& dilated = surface.dilated;
  const PointNormals& normals = surface.normals;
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

  // 2.2 + 2.3 per cluster: network, inclined-roof retention, densification.
  // Surface samples are drawn once over the whole scene and both they and
  // the LiDAR points are bucketed, so each cluster touches only its own box
  // (linear in the number of clusters, not quadratic).
  std::mt19937_64 rng(params.tsp.seed);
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
  for (size_t ci = 0; ci < res.clusters.size(); ++ci) {
    if (cancel.IsCancelled()) return absl::CancelledError("cancelled");
    progress.Report(
        "viewpoints",
        static_cast<double>(ci) / static_cast<double>(res.clusters.size()),
        StrCat("cluster ", ci + 1, " of ", res.clusters.size()));
    const detect::RoiCluster& cl = res.clusters[ci];
    std::vector<const std::vector<geometry::Ring2>*> regions;
    for (const int m : cl.members)
      regions.push_back(
          &res.detection.rois[static_cast<size_t>(m)].buffered_polygon);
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
      ASSIGN_OR_RETURN(auto net,
                       viewpoints::PlanNadirNetwork(
                           static_cast<int>(ci), cl, res.detection.rois,
                           params.camera, params.network, height, overlap));
      const auto kept = viewpoints::RetainInclinedRoofViewpoints(
          net.removed, cells, params.inclined);
      net.viewpoints.insert(net.viewpoints.end(), kept.begin(), kept.end());
      std::vector<viewpoints::Viewpoint> flyable;
      for (const auto& v : net.viewpoints) {
        if (dilated_rc->Clear(
                v.position,
                v.position + Eigen::Vector3d(0, 0, params.clearance_ray_m)))
          flyable.push_back(v);
        else
          ++net.unflyable;
      }
      net.viewpoints = std::move(flyable);
      ASSIGN_OR_RETURN(auto rep, visibility::EvaluateVisibility(
                                     *scene_rc, samples, net.viewpoints,
                                     params.camera, params.visibility, cancel));
      return std::make_pair(std::move(net), std::move(rep));
    };
    ASSIGN_OR_RETURN(auto dens,
                     viewpoints::Densify(network_at, params.densify, cancel));
    res.unsafe_viewpoints_removed += dens.network.unflyable;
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
    res.table.push_back(row);
    res.viewpoints.insert(res.viewpoints.end(), dens.network.viewpoints.begin(),
                          dens.network.viewpoints.end());
  }
  progress.Report("viewpoints", 1.0,
                  StrCat(res.viewpoints.size(), " viewpoints"));
  progress.Intermediate("viewpoints", ViewpointsJson(res.viewpoints));
  end_stage("viewpoints");
  if (res.viewpoints.empty())
    return absl::FailedPreconditionError(
        "every viewpoint is inside the inflated scene");

  // 2.4 routing: both solvers on the same stops; the chosen one flies.
  routing::RouteRequest req;
  for (const auto& v : res.viewpoints) req.stops.push_back(v.position);
  double flying = -std::numeric_limits<double>::infinity();
  for (const auto& v : res.viewpoints)
    flying = std::max(flying, v.position.z());
  std::optional<Eigen::Vector3d> climb;
  if (params.takeoff) {
    climb = Eigen::Vector3d(params.takeoff->x(), params.takeoff->y(), flying);
    req.takeoff = climb;  // route from the top of the climb
  }
  req.return_to_takeoff = params.return_to_takeoff;
  req.solver = params.tsp;
  req.ga = params.ga;
  req.ga.seed = params.tsp.seed;
  req.algorithm = routing::RouteRequest::Algorithm::kLocalSearch;
  ASSIGN_OR_RETURN(const routing::Route local,
                   routing::PlanRoute(req, cancel, progress));
  req.algorithm = routing::RouteRequest::Algorithm::kGenetic;
  ASSIGN_OR_RETURN(const routing::Route ga,
                   routing::PlanRoute(req, cancel, progress));
  res.local_search_length_m = local.length_m;
  res.local_search_time_s = local.solve_time_s;
  res.ga_length_m = ga.length_m;
  res.ga_time_s = ga.solve_time_s;
  const routing::Route& route =
      params.algorithm == routing::RouteRequest::Algorithm::kGenetic ? ga
                                                                     : local;
  res.route_length_m = route.length_m;
  end_stage("route");

  // 2.5 obstacle avoidance on every leg.
  std::vector<Eigen::Vector3d> path;
  if (climb) path.push_back(*climb);
  std::vector<viewpoints::Viewpoint> ordered;
  for (const int i : route.order) {
    ordered.push_back(res.viewpoints[static_cast<size_t>(i)]);
    path.push_back(res.viewpoints[static_cast<size_t>(i)].position);
  }
  if (climb && route.closed) path.push_back(*climb);
  if (!climb && route.closed) path.push_back(path.front());
  if (params.takeoff) {
    // The climb column above takeoff must be free above the inflated ground.
    const Eigen::Vector3d base =
        *params.takeoff + Eigen::Vector3d(0, 0, params.safety_distance_m + 1.0);
    if (base.z() < climb->z() && !dilated_rc->Clear(base, *climb)) {
      return absl::FailedPreconditionError(
          "the climb above the takeoff point is obstructed");
    }
  }
  progress.Report("avoid", 0.0, StrCat(path.size() - 1, " legs"));
  std::vector<Eigen::Vector3d> safe;
  if (params.detour_method == RepairParams::DetourMethod::kRayScan) {
    ASSIGN_OR_RETURN(
        safe, routing::AvoidObstacles(*dilated_rc, path, params.detour, cancel,
                                      &res.avoidance));
  } else {
    safe.push_back(path[0]);
    for (size_t i = 1; i < path.size(); ++i) {
      ++res.avoidance.legs;
      ompl_planner::OmplParams op;
      op.time_budget_s = params.ompl_time_budget_s;
      op.seed = params.tsp.seed;
      ASSIGN_OR_RETURN(const auto leg,
                       ompl_planner::PlanClearPath(*dilated_rc, path[i - 1],
                                                   path[i], op, cancel));
      const bool straight = leg.outcome == ompl_planner::PlanOutcome::kExact &&
                            leg.points.size() == 2;
      if (!straight) ++res.avoidance.colliding_legs;
      if (leg.outcome != ompl_planner::PlanOutcome::kExact) {
        ++res.avoidance.infeasible_legs;
        safe.push_back(path[i]);
        continue;
      }
      if (!straight)
        res.avoidance.added_length_m +=
            leg.length_m - (path[i] - path[i - 1]).norm();
      safe.insert(safe.end(), leg.points.begin() + 1, leg.points.end());
    }
  }
  if (res.avoidance.infeasible_legs > 0) {
    return absl::FailedPreconditionError(
        StrCat(res.avoidance.infeasible_legs,
               " leg(s) cannot be routed around the inflated scene"));
  }
  progress.Report("avoid", 1.0,
                  StrCat(res.avoidance.colliding_legs, " legs detoured"));
  end_stage("avoid");
  res.viewpoints = ordered;

  // Mission: takeoff, climb, viewpoints and detour points, descent, land.
  mission::Mission& m = res.mission;
  m.crs = crs;
  std::vector<bool> explicit_heading;
  const auto add = [&](mission::WaypointRole role, const Eigen::Vector3d& p,
                       bool photo) {
    mission::MissionWaypoint w;
    w.role = role;
    w.position = p;
    w.gimbal_pitch_rad = photo ? -M_PI / 2 : 0.0;
    if (photo) w.actions.push_back(mission::ActionType::kTakePhoto);
    m.waypoints.push_back(w);
    explicit_heading.push_back(photo);  // nadir photos keep heading 0
  };
  if (params.takeoff)
    add(mission::WaypointRole::kTakeoff, *params.takeoff, false);
  size_t next_vp = 0;
  // Without takeoff the last point closes the tour onto the first; the
  // mission says closed instead of repeating it.
  const size_t mission_points =
      !climb && route.closed && safe.size() > 1 ? safe.size() - 1 : safe.size();
  for (size_t k = 0; k < mission_points; ++k) {
    const Eigen::Vector3d& p = safe[k];
    const bool is_vp = next_vp < ordered.size() &&
                       (p - ordered[next_vp].position).norm() < 1e-9;
    if (is_vp) {
      add(mission::WaypointRole::kSurvey, p, true);
      m.waypoints.back().source_index = static_cast<int>(next_vp);
      ++next_vp;
    } else {
      add(mission::WaypointRole::kTransit, p, false);
    }
  }
  if (params.takeoff && route.closed)
    add(mission::WaypointRole::kReturn, *params.takeoff, false);
  m.closed = !params.takeoff && route.closed;
  double len = 0;
  for (size_t i = 1; i < m.waypoints.size(); ++i)
    len += (m.waypoints[i].position - m.waypoints[i - 1].position).norm();
  if (m.closed && m.waypoints.size() > 1)
    len += (m.waypoints.front().position - m.waypoints.back().position).norm();
  res.flight_length_m = len;
  m.length_m = len;
  std::unique_ptr<geo::CrsTransformer> to_wgs84;
  if (!geo::IsLocalCrs(crs)) {
    ASSIGN_OR_RETURN(to_wgs84, geo::CrsTransformer::ToWgs84(crs));
  }
  RETURN_IF_ERROR(
      mission::FinalizeMission(&m, explicit_heading, to_wgs84.get()));
  return res;
}

}  // namespace vantage::repair
