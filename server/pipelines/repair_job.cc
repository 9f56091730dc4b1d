#include "server/pipelines/repair_job.h"

#include <cmath>

#include "core/common/status_macros.h"
#include "core/common/strings.h"
#include "core/io/cityjson_reader.h"
#include "core/io/las_reader.h"
#include "core/mission/mission_io.h"
#include "core/pcl/pcl_io.h"
#include "core/repair/repair_pipeline.h"
#include "server/convert.h"

namespace vantage::server {

namespace {

absl::Status Range(const char* name, bool has, double v, double lo, double hi) {
  if (has && !(std::isfinite(v) && v >= lo && v <= hi)) {
    return absl::InvalidArgumentError(StrCat(name, " must be in [", lo, ", ", hi, "], got ", v));
  }
  return absl::OkStatus();
}

repair::RepairParams ToCore(const v1::RepairParams& p) {
  repair::RepairParams r;
  if (p.has_cell_size_m()) r.detection.cell_size_m = p.cell_size_m();
  if (p.has_outlier_threshold_m()) r.detection.outlier_threshold_m = p.outlier_threshold_m();
  if (p.has_min_area_m2()) r.detection.min_area_m2 = p.min_area_m2();
  if (p.has_buffer_m()) r.detection.buffer_m = p.buffer_m();
  if (p.has_merge_distance_m()) r.clustering.merge_distance_m = p.merge_distance_m();
  if (p.has_max_height_difference_m()) r.clustering.max_height_difference_m = p.max_height_difference_m();
  if (p.has_gsd_m()) r.network.gsd_m = p.gsd_m();
  if (p.has_min_relative_height_m()) r.network.min_relative_height_m = p.min_relative_height_m();
  if (p.has_focal_length_mm()) r.camera.focal_length_m = p.focal_length_mm() * 1e-3;
  if (p.has_pixel_size_um()) r.camera.pixel_size_m = p.pixel_size_um() * 1e-6;
  if (p.has_image_width_px()) r.camera.width_px = p.image_width_px();
  if (p.has_image_height_px()) r.camera.height_px = p.image_height_px();
  if (p.has_start_overlap()) r.densify.start_overlap = p.start_overlap();
  if (p.has_max_overlap()) r.densify.max_overlap = p.max_overlap();
  if (p.has_surface_density()) r.surface_density = p.surface_density();
  r.poisson_depth = p.has_poisson_depth() ? p.poisson_depth() : 8;
  if (p.has_safety_distance_m()) r.safety_distance_m = p.safety_distance_m();
  if (p.has_takeoff()) r.takeoff = Eigen::Vector3d(p.takeoff().x(), p.takeoff().y(), p.takeoff().z());
  r.return_to_takeoff = p.has_return_to_takeoff() ? p.return_to_takeoff() : true;
  r.algorithm = p.solver() == "ga" ? routing::RouteRequest::Algorithm::kGenetic
                                   : routing::RouteRequest::Algorithm::kLocalSearch;
  r.tsp.time_budget_s = p.time_budget_s() > 0 ? p.time_budget_s() : 5.0;
  if (p.has_max_observation_angle_deg()) r.visibility.max_observation_angle_rad = p.max_observation_angle_deg() * M_PI / 180;
  if (p.has_min_views()) r.visibility.min_views = p.min_views();
  if (p.has_min_gain_points()) r.densify.min_gain_points = p.min_gain_points();
  if (p.has_look_ahead()) r.densify.look_ahead = p.look_ahead();
  if (p.has_max_growth()) r.densify.max_growth = p.max_growth();
  r.use_ompl = p.detour_method() == "ompl";
  if (p.has_ompl_time_budget_s()) r.ompl_time_budget_s = p.ompl_time_budget_s();
  r.tsp.seed = p.seed();
  r.ga.seed = p.seed();
  r.seed = p.seed();
  return r;
}

void RingsToProto(const std::vector<detect::Ring2>& rings, google::protobuf::RepeatedPtrField<v1::PlanRing>* out) {
  for (const auto& ring : rings) {
    v1::PlanRing* r = out->Add();
    for (const auto& p : ring) {
      r->add_x(p.x());
      r->add_y(p.y());
    }
  }
}

}  // namespace

absl::Status ValidateRepairParams(const v1::RepairParams& p) {
  RETURN_IF_ERROR(Range("cell_size_m", p.has_cell_size_m(), p.cell_size_m(), 0.05, 10));
  RETURN_IF_ERROR(Range("outlier_threshold_m", p.has_outlier_threshold_m(), p.outlier_threshold_m(), 0.01, 50));
  RETURN_IF_ERROR(Range("min_area_m2", p.has_min_area_m2(), p.min_area_m2(), 0, 1e6));
  RETURN_IF_ERROR(Range("buffer_m", p.has_buffer_m(), p.buffer_m(), 0, 50));
  RETURN_IF_ERROR(Range("merge_distance_m", p.has_merge_distance_m(), p.merge_distance_m(), 0, 1000));
  RETURN_IF_ERROR(Range("max_height_difference_m", p.has_max_height_difference_m(), p.max_height_difference_m(), 0, 500));
  RETURN_IF_ERROR(Range("gsd_m", p.has_gsd_m(), p.gsd_m(), 0.001, 1));
  RETURN_IF_ERROR(Range("min_relative_height_m", p.has_min_relative_height_m(), p.min_relative_height_m(), 1, 500));
  RETURN_IF_ERROR(Range("focal_length_mm", p.has_focal_length_mm(), p.focal_length_mm(), 1, 500));
  RETURN_IF_ERROR(Range("pixel_size_um", p.has_pixel_size_um(), p.pixel_size_um(), 0.1, 100));
  RETURN_IF_ERROR(Range("image_width_px", p.has_image_width_px(), p.image_width_px(), 16, 100000));
  RETURN_IF_ERROR(Range("image_height_px", p.has_image_height_px(), p.image_height_px(), 16, 100000));
  RETURN_IF_ERROR(Range("start_overlap", p.has_start_overlap(), p.start_overlap(), 0.5, 0.9));
  RETURN_IF_ERROR(Range("max_overlap", p.has_max_overlap(), p.max_overlap(), 0.5, 0.94));
  RETURN_IF_ERROR(Range("surface_density", p.has_surface_density(), p.surface_density(), 0.1, 100));
  RETURN_IF_ERROR(Range("poisson_depth", p.has_poisson_depth(), p.poisson_depth(), 6, 11));
  RETURN_IF_ERROR(Range("safety_distance_m", p.has_safety_distance_m(), p.safety_distance_m(), 0.5, 49));
  RETURN_IF_ERROR(Range("time_budget_s", true, p.time_budget_s(), 0, 3600));
  RETURN_IF_ERROR(Range("max_observation_angle_deg", p.has_max_observation_angle_deg(), p.max_observation_angle_deg(), 1, 90));
  RETURN_IF_ERROR(Range("min_views", p.has_min_views(), p.min_views(), 1, 100));
  RETURN_IF_ERROR(Range("min_gain_points", p.has_min_gain_points(), p.min_gain_points(), 0, 1e9));
  RETURN_IF_ERROR(Range("look_ahead", p.has_look_ahead(), p.look_ahead(), 0, 10));
  RETURN_IF_ERROR(Range("max_growth", p.has_max_growth(), p.max_growth(), 0.01, 100));
  RETURN_IF_ERROR(Range("ompl_time_budget_s", p.has_ompl_time_budget_s(), p.ompl_time_budget_s(), 0.05, 600));
  if (!p.detour_method().empty() && p.detour_method() != "rayscan" && p.detour_method() != "ompl") {
    return absl::InvalidArgumentError(StrCat("detour_method must be 'rayscan' or 'ompl', got '", p.detour_method(), "'"));
  }
  if (!p.solver().empty() && p.solver() != "local" && p.solver() != "ga") {
    return absl::InvalidArgumentError(StrCat("solver must be 'local' or 'ga', got '", p.solver(), "'"));
  }
  if (p.has_takeoff()) RETURN_IF_ERROR(CheckFinite(p.takeoff(), "takeoff"));
  const auto core = ToCore(p);
  if (core.densify.start_overlap > core.densify.max_overlap) {
    return absl::InvalidArgumentError("start_overlap must not exceed max_overlap");
  }
  return absl::OkStatus();
}

absl::StatusOr<JobOutput> RunRepairJob(const JobInput& input, const CancelToken& cancel, ProgressSink& progress) {
  int city = -1, cloud = -1;
  for (size_t i = 0; i < input.scenes.size(); ++i) {
    if (input.scenes[i].kind == storage::SceneKind::kCityModel) city = static_cast<int>(i);
    if (input.scenes[i].kind == storage::SceneKind::kPointCloud) cloud = static_cast<int>(i);
  }
  if (input.scenes.size() != 2 || city < 0 || cloud < 0) {
    return absl::FailedPreconditionError("a repair job needs one CITY_MODEL and one POINT_CLOUD scene");
  }
  v1::RepairParams params;
  RETURN_IF_ERROR(FromJson(input.job->params_json, &params));
  RETURN_IF_ERROR(ValidateRepairParams(params));
  progress.Report("load", 0.0, "reading the city model and the point cloud");
  ASSIGN_OR_RETURN(const io::CityModel model, io::ReadCityJsonFile(input.payload_paths[static_cast<size_t>(city)]));
  const std::string& cloud_path = input.payload_paths[static_cast<size_t>(cloud)];
  const std::string& cloud_format = input.scenes[static_cast<size_t>(cloud)].format;
  ASSIGN_OR_RETURN(const geometry::PointCloud points, cloud_format == "las"
                                                          ? io::ReadLasFile(cloud_path)
                                                          : pcl_adapter::ReadPointCloudFile(cloud_path, cloud_format));
  progress.Report("load", 1.0, StrCat(model.buildings.size(), " buildings, ", points.size(), " points"));
  if (cancel.IsCancelled()) return absl::CancelledError("cancelled");

  const std::string& crs = input.scenes[static_cast<size_t>(city)].crs;
  ASSIGN_OR_RETURN(const repair::RepairResult r, repair::RunRepair(model, points, crs, ToCore(params), cancel, progress));

  JobOutput out;
  v1::RepairResult* pr = out.result.mutable_repair();
  std::vector<int> cluster_of(r.detection.rois.size(), -1);
  for (size_t c = 0; c < r.clusters.size(); ++c) {
    for (const int m : r.clusters[c].members) cluster_of[static_cast<size_t>(m)] = static_cast<int>(c);
  }
  for (size_t i = 0; i < r.detection.rois.size(); ++i) {
    const detect::Roi& roi = r.detection.rois[i];
    v1::RepairRoi* p = pr->add_rois();
    p->set_index(static_cast<int32_t>(i));
    p->set_building_id(roi.building_id);
    p->set_kind(std::string(detect::ErrorKindName(roi.kind)));
    p->set_area_m2(roi.area_m2);
    p->set_buffered_area_m2(roi.buffered_area_m2);
    p->set_mean_deviation_m(roi.mean_deviation_m);
    p->set_max_deviation_m(roi.max_deviation_m);
    p->set_roof_height_m(roi.roof_height_m);
    p->set_cluster(cluster_of[i]);
    RingsToProto(roi.polygon, p->mutable_polygon());
  }
  for (const auto& row : r.table) {
    v1::RepairCluster* c = pr->add_clusters();
    c->set_cluster(row.cluster);
    for (const int m : row.rois) c->add_rois(m);
    c->set_relative_height_m(row.relative_height_m);
    c->set_flying_height_m(row.flying_height_m);
    c->set_overlap(row.overlap);
    c->set_gsd_m(row.gsd_m);
    c->set_viewpoint_count(row.viewpoints);
    c->set_kept_for_inclined_roofs(row.kept_for_inclined_roofs);
    c->set_visibility_rate(row.visibility_rate);
    c->set_eligible_points(row.eligible_points);
    c->set_seen_points(row.seen_points);
  }
  pr->set_viewpoint_count(static_cast<int32_t>(r.viewpoints.size()));
  pr->set_unsafe_viewpoints_removed(r.unsafe_viewpoints_removed);
  pr->set_solver(params.solver() == "ga" ? "ga" : "local");
  pr->set_route_length_m(r.route_length_m);
  pr->set_local_search_length_m(r.local_search_length_m);
  pr->set_ga_length_m(r.ga_length_m);
  pr->set_local_search_time_s(r.local_search_time_s);
  pr->set_ga_time_s(r.ga_time_s);
  pr->set_detoured_legs(r.avoidance.colliding_legs);
  pr->set_detour_added_m(r.avoidance.added_length_m);
  pr->set_flight_length_m(r.flight_length_m);
  for (const auto& [stage, secs] : r.stage_seconds) {
    v1::StageTime* st = pr->add_stages();
    st->set_stage(stage);
    st->set_seconds(secs);
  }
  out.result.set_mission_count(1);
  out.artifacts.push_back({MissionArtifactName(0), "application/json", mission::MissionToJson(r.mission)});
  out.artifacts.push_back({"rois.geojson", "application/geo+json", repair::RoisGeoJson(r, crs)});
  return out;
}

}  // namespace vantage::server
