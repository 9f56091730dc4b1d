#include "server/pipelines/repair_job.h"

#include "core/common/status_macros.h"
#include "core/common/strings.h"
#include "core/geo/crs_transformer.h"
#include "core/io/cityjson_reader.h"
#include "core/io/las_reader.h"
#include "core/mission/mission_io.h"
#include "core/pcl_adapter/pcl_io.h"
#include "core/repair/repair_pipeline.h"
#include "core/repair/rois_geojson.h"
#include "server/convert.h"
#include "server/pipelines/district_job.h"
#include "server/pipelines/fleet_output.h"

namespace vantage::server {

namespace {

// Scene roles, in JobKind::roles order.
constexpr size_t kCityRole = 0;
constexpr size_t kCloudRole = 1;

void RingsToProto(const std::vector<geometry::Ring2>& rings,
                  google::protobuf::RepeatedPtrField<v1::PlanRing>* out) {
  for (const auto& ring : rings) {
    v1::PlanRing* r = out->Add();
    for (const auto& p : ring) {
      r->add_x(p.x());
      r->add_y(p.y());
    }
  }
}

absl::StatusOr<JobOutput> RunRepair(const JobInput& input,
                                    const repair::RepairParams& params,
                                    const CancelToken& cancel,
                                    ProgressSink& progress) {
  if (params.tiling.tile_size_m > 0) {
    return RunDistrictRepair(input, params, cancel, progress);
  }
  ASSIGN_OR_RETURN(const RepairScenes in,
                   LoadRepairScenes(input, cancel, progress));
  ASSIGN_OR_RETURN(
      const repair::RepairResult r,
      repair::RunRepair(in.model, in.cloud, in.crs, params, cancel, progress));
  return RepairJobOutput(r, params, in.crs);
}

absl::Status CheckScenes(const std::vector<storage::SceneRecord>& s) {
  return CheckUsableInCrs(
      s[kCloudRole].crs, s[kCityRole].crs, "the point cloud", "the city model",
      " (upload the point cloud with heights on the city model's datum)");
}

}  // namespace

absl::StatusOr<RepairScenes> LoadRepairScenes(const JobInput& input,
                                              const CancelToken& cancel,
                                              ProgressSink& progress) {
  progress.Report("load", 0.0, "reading the city model and the point cloud");
  RepairScenes out;
  ASSIGN_OR_RETURN(out.model,
                   io::ReadCityJsonFile(input.payload_paths[kCityRole]));
  const std::string& cloud_path = input.payload_paths[kCloudRole];
  const std::string& cloud_format = input.scenes[kCloudRole].format;
  ASSIGN_OR_RETURN(
      geometry::PointCloud points,
      cloud_format == "las" || cloud_format == "laz"
          ? io::ReadLasFile(cloud_path)
          : pcl_adapter::ReadPointCloudFile(cloud_path, cloud_format));
  progress.Report("load", 1.0,
                  StrCat(out.model.buildings.size(), " buildings, ",
                         points.size(), " points"));
  if (cancel.IsCancelled()) return absl::CancelledError("cancelled");
  out.crs = input.scenes[kCityRole].crs;
  ASSIGN_OR_RETURN(
      out.cloud, CloudInCityCrs(std::move(points), input.scenes[kCloudRole].crs,
                                out.crs, cancel, progress));
  return out;
}

absl::Status CheckUsableInCrs(const std::string& from, const std::string& to,
                              std::string_view what, std::string_view target,
                              std::string_view datum_hint) {
  const auto refuse = [&](std::string_view why) {
    return absl::FailedPreconditionError(StrCat(
        what, "'s CRS ", geo::DescribeCrs(from), " cannot be brought into ",
        target, "'s CRS ", geo::DescribeCrs(to), ": ", why));
  };
  // Both were validated at upload; a read error here is a PROJ database
  // change since, and the same refusal.
  if (absl::Status t = geo::CheckHorizontalTransformExists(from, to); !t.ok()) {
    return refuse("no transformation exists between them");
  }
  const absl::StatusOr<bool> vertical = geo::VerticalDatumsDiffer(from, to);
  if (!vertical.ok()) return refuse(std::string(vertical.status().message()));
  if (*vertical) {
    return refuse(
        StrCat("their vertical datums differ and heights are not converted",
               datum_hint));
  }
  return absl::OkStatus();
}

absl::Status TransformHorizontally(std::vector<Eigen::Vector3d>* points,
                                   const std::string& from,
                                   const std::string& to,
                                   const CancelToken& cancel) {
  ASSIGN_OR_RETURN(const auto t, geo::CrsTransformer::Horizontal(from, to));
  for (size_t i = 0; i < points->size(); ++i) {
    if ((i & 0xFFFF) == 0 && cancel.IsCancelled())
      return absl::CancelledError("cancelled");
    ASSIGN_OR_RETURN((*points)[i], t->Transform((*points)[i]));
  }
  return absl::OkStatus();
}

absl::StatusOr<geometry::PointCloud> CloudInCityCrs(
    geometry::PointCloud cloud, const std::string& cloud_crs,
    const std::string& city_crs, const CancelToken& cancel,
    ProgressSink& progress) {
  ASSIGN_OR_RETURN(const bool same,
                   geo::HorizontalCrsEquivalent(cloud_crs, city_crs));
  if (same) return cloud;
  progress.Report("load", 1.0,
                  StrCat("transforming the point cloud from ", cloud_crs,
                         " to ", city_crs));
  RETURN_IF_ERROR(
      TransformHorizontally(&cloud.points, cloud_crs, city_crs, cancel));
  return cloud;
}

absl::StatusOr<JobOutput> RepairJobOutput(const repair::RepairResult& r,
                                          const repair::RepairParams& params,
                                          const std::string& crs) {
  JobOutput out;
  v1::RepairResult* pr = out.result.mutable_repair();
  std::vector<int> cluster_of(r.detection.rois.size(), -1);
  for (size_t c = 0; c < r.clusters.size(); ++c) {
    for (const int m : r.clusters[c].members)
      cluster_of[static_cast<size_t>(m)] = static_cast<int>(c);
  }
  v1::RepairRois rois;
  for (size_t i = 0; i < r.detection.rois.size(); ++i) {
    const detect::Roi& roi = r.detection.rois[i];
    v1::RepairRoi* p = rois.add_rois();
    p->set_index(static_cast<int32_t>(i));
    p->set_building_id(roi.building_id);
    p->set_kind(roi.kind == detect::ErrorKind::kNoData ? v1::ROI_KIND_NO_DATA
                                                       : v1::ROI_KIND_OUTLIER);
    p->set_area_m2(roi.area_m2);
    p->set_buffered_area_m2(roi.buffered_area_m2);
    p->set_mean_deviation_m(roi.mean_deviation_m);
    p->set_max_deviation_m(roi.max_deviation_m);
    p->set_roof_height_m(roi.roof_height_m);
    p->set_cluster(cluster_of[i]);
    RingsToProto(roi.polygon, p->mutable_polygon());
    if (roi.kind == detect::ErrorKind::kNoData) {
      pr->set_no_data_roi_count(pr->no_data_roi_count() + 1);
    } else {
      pr->set_outlier_roi_count(pr->outlier_roi_count() + 1);
    }
  }
  v1::RepairClusters clusters;
  double rate_sum = 0;
  for (const auto& row : r.table) {
    v1::RepairCluster* c = clusters.add_clusters();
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
    c->set_top_m(row.top_m);
    c->set_gsd_met(row.gsd_met);
    c->set_unsafe_viewpoints_removed(row.unsafe_viewpoints_removed);
    rate_sum += row.visibility_rate;
  }
  pr->set_roi_count(rois.rois_size());
  pr->set_cluster_count(clusters.clusters_size());
  pr->set_mean_visibility_rate(
      r.table.empty() ? 0 : rate_sum / static_cast<double>(r.table.size()));
  pr->set_viewpoint_count(static_cast<int32_t>(r.viewpoints.size()));
  pr->set_unsafe_viewpoints_removed(r.unsafe_viewpoints_removed);
  pr->set_solver(SolverToProto(params.routing.solver));
  // Fields 6-10 compared both solvers on the same stops until issue 8; the
  // chosen solver's straight route now, the baselines in bench/.
  pr->set_route_length_m(r.fleet.total_length_m);
  pr->set_detoured_legs(r.fleet.colliding_legs);
  pr->set_detour_added_m(0);
  pr->set_flight_length_m(r.flight_length_m);
  FleetSummaryToProto(r.fleet, crs, pr->mutable_fleet());
  for (const auto& [stage, secs] : r.stage_seconds) {
    v1::StageTime* st = pr->add_stages();
    st->set_stage(stage);
    st->set_seconds(secs);
  }
  RETURN_IF_ERROR(AddMissionArtifacts(r.fleet, &out));
  // RFC 7946 for GIS tools and web maps; the scene-CRS outlines beside it.
  // A LOCAL scene has no WGS84, so only the latter.
  if (!geo::IsLocalCrs(crs)) {
    ASSIGN_OR_RETURN(std::string wgs84, repair::RoisGeoJson(r, crs));
    out.artifacts.push_back(
        {"rois.geojson", "application/geo+json", std::move(wgs84)});
  }
  out.artifacts.push_back({"rois.scene-crs.geojson", "application/geo+json",
                           repair::RoisSceneCrsGeoJson(r, crs)});
  out.artifacts.push_back({"rois.json", "application/json", ToJson(rois)});
  out.artifacts.push_back(
      {"clusters.json", "application/json", ToJson(clusters)});
  return out;
}

std::vector<SceneRole> RepairSceneRoles() {
  return {
      {"city_model",
       storage::SceneKind::kCityModel,
       {},
       "the LoD1/LoD2 model to check (CityJSON)"},
      {"point_cloud",
       storage::SceneKind::kPointCloud,
       {"las", "laz", "ply", "pcd"},
       "the airborne LiDAR the model was built from; another horizontal CRS "
       "is transformed to the model's, heights must share its datum"},
  };
}

JobKind RepairJobKind() {
  JobKind k;
  k.name = "repair";
  k.type = v1::JOB_TYPE_REPAIR;
  k.title = "LoD2 model repair flight (paper 000)";
  k.description =
      "Finds where a city model disagrees with the LiDAR it was built from "
      "(no-data and outlier roof regions), "
      "plans local nadir camera networks over those regions only, densifies "
      "them by the visibility test and "
      "routes one or several UAVs through them clear of the inflated scene "
      "(the fleet routing of `route`).";
  k.roles = RepairSceneRoles();
  k.check_scenes = CheckScenes;
  // Weights: shares of a run's time. Delft sample, defaults: load 0.13 s,
  // detect 0.04, cluster 0.08, surface 0.22, viewpoints 1.5, route 5 (the
  // budget), mission 0.05; 1 km^2 (docs/repair.md): surface 25 %,
  // viewpoints 15 %, route 55 %. "tiles" only in a district job
  // (docs/district.md: about 2/3 of its time); a job that skips it gives
  // its share to the stages after it.
  k.stages = {{"load", 4},    {"detect", 2},   {"cluster", 1},
              {"tiles", 120}, {"surface", 12}, {"viewpoints", 18},
              {"route", 60},  {"mission", 1}};
  return WithParams<v1::RepairParams, repair::RepairParams>(std::move(k),
                                                            RunRepair);
}

}  // namespace vantage::server
