#include "server/pipelines/reconstruct_job.h"

#include "core/common/status_macros.h"
#include "core/common/strings.h"
#include "core/geo/crs_transformer.h"
#include "core/geo/planning_frame.h"
#include "core/io/camera_poses.h"
#include "core/io/las_reader.h"
#include "core/pcl_adapter/pcl_io.h"
#include "core/reconstruct/reconstruct_output.h"
#include "core/reconstruct/reconstruct_pipeline.h"
#include "core/reconstruct/target_mesh.h"
#include "server/convert.h"
#include "server/pipelines/fleet_output.h"
#include "server/pipelines/repair_job.h"

namespace vantage::server {

namespace {

v1::NetworkScore* RowToProto(const reconstruct::NetworkRow& row,
                             v1::NetworkScore* out) {
  out->set_name(row.name);
  out->set_images(row.images);
  out->set_coverage(row.score.coverage);
  out->set_covered(row.score.covered);
  out->set_targets(row.score.targets);
  out->set_seen(row.score.seen);
  out->set_median_semi_major_m(row.score.median_semi_major_m);
  out->set_p95_semi_major_m(row.score.p95_semi_major_m);
  out->set_max_semi_major_m(row.score.max_semi_major_m);
  out->set_precise_share(row.score.precise_share);
  out->set_path_length_m(row.path_length_m);
  out->set_flight_time_s(row.flight_time_s);
  out->set_description(row.description);
  return out;
}

// The scene of `kind` among the given ones (roles are distinct kinds), or
// -1.
int SceneOfKind(const JobInput& input, storage::SceneKind kind) {
  for (size_t i = 0; i < input.scenes.size(); ++i) {
    if (input.scenes[i].kind == kind) return static_cast<int>(i);
  }
  return -1;
}

absl::StatusOr<JobOutput> RunReconstructJob(
    const JobInput& input, const reconstruct::ReconstructParams& params,
    const CancelToken& cancel, ProgressSink& progress) {
  const storage::SceneRecord& ts = input.scenes[0];
  progress.Report("load", 0.0, StrCat("reading the target ", ts.id));
  reconstruct::TargetMeshOptions mo;
  mo.include_ground = params.include_ground;
  ASSIGN_OR_RETURN(reconstruct::TargetMesh target,
                   reconstruct::LoadTargetMesh(input.payload_paths[0],
                                               ts.format, mo, cancel));
  ASSIGN_OR_RETURN(const geo::PlanningFrame frame,
                   geo::PlanningFrameFor(ts.crs, target.mesh.vertices));
  if (frame.to_planning != nullptr) {
    for (auto& v : target.mesh.vertices) {
      ASSIGN_OR_RETURN(v, frame.ToPlanning(v));
    }
  }
  progress.Report("load", 1.0,
                  StrCat(target.mesh.triangles.size(), " triangles, ",
                         target.building_count, " building(s)"));
  if (cancel.IsCancelled()) return absl::CancelledError("cancelled");

  reconstruct::ReconstructRequest req;
  req.target = &target;
  req.params = params;
  // Takeoff sites are given in the scene CRS.
  for (auto& t : req.params.routing.takeoff) {
    ASSIGN_OR_RETURN(t, frame.ToPlanning(t));
  }
  const int cloud = SceneOfKind(input, storage::SceneKind::kPointCloud);
  if (cloud >= 0) {
    const storage::SceneRecord& cs = input.scenes[cloud];
    const std::string& path = input.payload_paths[cloud];
    progress.Report("load", 1.0, StrCat("reading the prior cloud ", cs.id));
    ASSIGN_OR_RETURN(geometry::PointCloud pc,
                     cs.format == "las" || cs.format == "laz"
                         ? io::ReadLasFile(path)
                         : pcl_adapter::ReadPointCloudFile(path, cs.format));
    ASSIGN_OR_RETURN(
        pc, CloudInCityCrs(std::move(pc), cs.crs, frame.crs, cancel, progress));
    req.prior.emplace();
    req.prior->dim_points = std::move(pc.points);
  }
  const int cams = SceneOfKind(input, storage::SceneKind::kCameras);
  if (cams >= 0) {
    const storage::SceneRecord& cs = input.scenes[cams];
    ASSIGN_OR_RETURN(std::vector<io::CameraPoseRecord> poses,
                     io::ReadCameraPosesFile(input.payload_paths[cams]));
    ASSIGN_OR_RETURN(const bool same,
                     geo::HorizontalCrsEquivalent(cs.crs, frame.crs));
    if (!same) {
      std::vector<Eigen::Vector3d> positions;
      for (const auto& c : poses) positions.push_back(c.position);
      RETURN_IF_ERROR(
          TransformHorizontally(&positions, cs.crs, frame.crs, cancel));
      for (size_t i = 0; i < poses.size(); ++i)
        poses[i].position = positions[i];
    }
    if (!req.prior.has_value()) req.prior.emplace();
    req.prior->cameras = std::move(poses);
  }
  req.crs = frame.crs;
  req.to_wgs84 = frame.to_wgs84.get();
  req.heights = frame.heights.get();
  req.grid_north = frame.grid_north.get();

  ASSIGN_OR_RETURN(const reconstruct::ReconstructResult r,
                   reconstruct::RunReconstruct(req, cancel, progress));

  JobOutput out;
  v1::ReconstructResult* pr = out.result.mutable_reconstruct();
  pr->set_sample_count(static_cast<int32_t>(r.samples.size()));
  pr->set_sample_spacing_m(r.sample_spacing_m);
  pr->set_target_samples(r.target_samples);
  pr->set_downward_samples(r.downward_samples);
  pr->set_unreachable_samples(r.unreachable_samples);
  pr->set_complete_samples(r.complete_samples);
  pr->set_incomplete_regions(r.completeness ? r.completeness->region_count : 0);
  pr->set_candidate_count(r.candidates);
  v1::ViewFilterCounts* f = pr->mutable_filters();
  f->set_considered(r.filters.considered);
  f->set_kept(r.filters.kept);
  f->set_below_safety_altitude(r.filters.rejected[1]);
  f->set_too_close_to_model(r.filters.rejected[2]);
  f->set_gimbal_range(r.filters.rejected[3]);
  f->set_nothing_seen(r.filters.rejected[4]);
  f->set_incidence(r.filters.rejected[5]);
  pr->set_view_count(static_cast<int32_t>(r.views.size()));
  pr->set_prior_view_count(static_cast<int32_t>(r.prior_views.size()));
  pr->set_refined(r.selection.refined);
  pr->set_precision_added(r.selection.precision_added);
  pr->set_redundant_removed(r.selection.redundant_removed);
  pr->set_supplemented(r.selection.supplemented);
  pr->set_target_reached(r.selection.target_reached);
  RowToProto(r.ours, pr->mutable_ours());
  for (const auto& b : r.baselines) RowToProto(b, pr->add_baselines());
  FleetSummaryToProto(r.fleet, frame.crs, pr->mutable_fleet());
  for (const auto& [stage, secs] : r.stage_seconds) {
    v1::StageTime* st = pr->add_stages();
    st->set_stage(stage);
    st->set_seconds(secs);
  }
  pr->set_rays(r.rays);
  pr->set_obstacle_triangles(r.obstacle_triangles);
  for (const auto& n : r.notes) pr->add_notes(n);
  pr->set_view_distance_m(params.ViewDistanceM());
  pr->set_gsd_m(params.gsd_m);
  RETURN_IF_ERROR(AddMissionArtifacts(r.fleet, &out));
  out.artifacts.push_back(
      {"views.json", "application/json", reconstruct::ViewsJson(r, frame.crs)});
  out.artifacts.push_back(
      {"samples.csv", "text/csv", reconstruct::SamplesCsv(r)});
  return out;
}

absl::Status CheckScenes(const std::vector<storage::SceneRecord>& s) {
  const std::string& target = s[0].crs;
  for (size_t i = 1; i < s.size(); ++i) {
    const std::string& other = s[i].crs;
    const auto refuse = [&](const std::string& why) {
      return absl::FailedPreconditionError(StrCat(
          "the prior scene ", s[i].id, "'s CRS ", geo::DescribeCrs(other),
          " cannot be brought into the "
          "target's CRS ",
          geo::DescribeCrs(target), ": ", why));
    };
    if (geo::IsLocalCrs(target) != geo::IsLocalCrs(other)) {
      return refuse("one is LOCAL");
    }
    if (geo::IsLocalCrs(target)) continue;
    RETURN_IF_ERROR(CheckUsableInCrs(
        other, target, StrCat("the prior scene ", s[i].id), "the target"));
  }
  return absl::OkStatus();
}

}  // namespace

JobKind ReconstructJobKind() {
  JobKind k;
  k.name = "reconstruct";
  k.type = v1::JOB_TYPE_RECONSTRUCT;
  k.title = "Model-based views for 3D reconstruction (papers 001-003)";
  k.description =
      "Plans the fewest oblique and nadir camera poses around a coarse "
      "model (a city model or a mesh) so that the reachable surface is seen "
      "by min_views views within the incidence, parallax and baseline "
      "constraints and reaches the precision bound; optionally completes a "
      "prior flight's incomplete regions only; scores three conventional "
      "patterns alike and flies the views with one or several drones clear "
      "of the model inflated by the clearance.";
  k.roles = {
      {"target",
       storage::SceneKind::kCityModel,
       {"cityjson", "cityjsonseq", "obj", "ply", "off"},
       "the coarse model to reconstruct: a city model (every building) or a "
       "mesh",
       {storage::SceneKind::kMesh}},
      {"prior_cloud",
       storage::SceneKind::kPointCloud,
       {"las", "laz", "ply", "pcd"},
       "the dense-matching point cloud of a prior flight (001): only its "
       "incomplete regions are planned",
       {},
       /*optional=*/true},
      {"prior_cameras",
       storage::SceneKind::kCameras,
       {},
       "the camera poses of the prior flight (001): they count towards "
       "coverage and precision",
       {},
       /*optional=*/true},
  };
  k.check_scenes = CheckScenes;
  // Weights: shares of a run's time; the route under its 5 s budget is
  // most of a default run on a 3D BAG block (load 0.15 s, the view
  // stages 0.05-0.1 s each, obstacles 0.1, baselines 0.1, route 5), the
  // visibility stages grow with the surface (candidates, select).
  k.stages = {{"load", 3},       {"samples", 3},   {"candidates", 8},
              {"prior", 5},      {"select", 8},    {"precision", 3},
              {"redundancy", 3}, {"obstacles", 3}, {"baselines", 4},
              {"route", 58},     {"mission", 2}};
  return WithParams<v1::ReconstructParams, reconstruct::ReconstructParams>(
      std::move(k), RunReconstructJob);
}

}  // namespace vantage::server
