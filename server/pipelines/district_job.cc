#include "server/pipelines/district_job.h"

#include <chrono>
#include <map>

#include "core/common/status_macros.h"
#include "core/common/strings.h"
#include "core/geo/crs_transformer.h"
#include "core/io/las_reader.h"
#include "core/pcl_adapter/pcl_io.h"
#include "core/repair/tiling.h"
#include "server/convert.h"
#include "server/pipelines/repair_job.h"

namespace vantage::server {

namespace {

using Clock = std::chrono::steady_clock;

double Seconds(Clock::time_point t0) {
  return std::chrono::duration<double>(Clock::now() - t0).count();
}

// How often the parent looks at its tiles while other replicas run them.
constexpr int64_t kPollMs = 100;

std::string TileKey(const std::string& parent, size_t i) {
  return StrCat(parent, "/tile/", i);
}

// How far a running tile is: its newest progress event's overall (over
// the tile's stages, never going back; 0 when none). The fraction of its
// current stage would restart at 0 with every stage.
double ProgressFraction(const storage::JobRecord& j) {
  if (j.progress_json.empty()) return 0;
  v1::Progress p;
  if (!FromJson(j.progress_json, &p, /*lenient=*/true).ok()) return 0;
  return std::clamp(p.overall(), 0.0, 1.0);
}

// Cancels every tile that has not ended; errors are logged by the store's
// callers and do not hide the reason the parent stops.
void CancelTiles(SubJobs& sub, const std::vector<std::string>& ids) {
  for (const std::string& id : ids) (void)sub.Cancel(id);
}

// Whether cancel was requested for the parent itself (not a shutdown or a
// lost lease, after which the tiles stay queued for the parent's re-run).
bool ParentCancelRequested(SubJobs& sub, const std::string& id) {
  const auto me = sub.Get(id);
  return me.ok() && me->cancel_requested;
}

// Scene roles, in RepairSceneRoles order.
constexpr size_t kCloudRole = 1;

absl::StatusOr<std::vector<repair::TileWork>> Tiles(
    const repair::RepairResult& r, const repair::RepairParams& params) {
  return repair::AssignClustersToTiles(
      r.clusters, params.tiling.tile_size_m,
      std::max(params.tiling.tile_margin_m,
               repair::RequiredTileMarginM(params)));
}

}  // namespace

absl::StatusOr<JobOutput> RunDistrictRepair(const JobInput& input,
                                            const repair::RepairParams& params,
                                            const CancelToken& cancel,
                                            ProgressSink& progress) {
  if (input.sub_jobs == nullptr)
    return absl::FailedPreconditionError(
        "a district repair (tile_size_m > 0) runs only in a worker");
  SubJobs& sub = *input.sub_jobs;
  const std::string& parent_id = input.job->id;
  ASSIGN_OR_RETURN(const RepairScenes in,
                   LoadRepairScenes(input, cancel, progress));
  // Detection and clustering are a small share of the job (docs/repair.md:
  // 0.2-0.3 s of 32-39 s at 1 km^2) and clustering is a global single
  // linkage: done once here, so the ROIs are those of the untiled job by
  // construction; every tile repeats them to know its clusters.
  repair::RepairResult res;
  RETURN_IF_ERROR(repair::DetectAndCluster(in.model, in.cloud, in.crs, params,
                                           cancel, progress, &res));
  ASSIGN_OR_RETURN(const std::vector<repair::TileWork> tiles,
                   Tiles(res, params));
  const size_t n = tiles.size();

  // Every tile's clusters and their ROIs as this job's own artifacts, so a
  // tile reads its input by name instead of re-reading the city model and
  // repeating the detection (5.5 s of every tile's 10 s at 500 m tiles;
  // docs/district.md). Deterministic, so a re-run parent writes the same.
  {
    std::vector<storage::Artifact> inputs;
    for (size_t i = 0; i < n; ++i) {
      ASSIGN_OR_RETURN(const repair::TileInput ti,
                       repair::MakeTileInput(static_cast<int>(i), tiles[i],
                                             res.detection, res.clusters));
      inputs.push_back({TileInputArtifact(static_cast<int>(i)),
                        "application/json", repair::TileInputToJson(ti)});
    }
    RETURN_IF_ERROR(sub.PutOwnArtifacts(inputs));
  }

  // Fan out. The idempotency key makes a re-run of this parent (its worker
  // crashed) re-find the tiles instead of submitting them again.
  auto stage = Clock::now();
  std::vector<std::string> ids;
  for (size_t i = 0; i < n; ++i) {
    storage::NewJob job;
    job.type = kRepairTileKind;
    job.scene_ids = input.job->scene_ids;
    job.params_json = input.job->params_json;
    job.idempotency_key = TileKey(parent_id, i);
    job.labels = {{kParentLabel, parent_id}, {kTileLabel, StrCat(i)}};
    job.max_attempts = input.job->max_attempts;
    job.queued_event_json = storage::StateEventJson(
        storage::JobState::kQueued, 0,
        StrCat("tile ", i, " of ", n, " of district job ", parent_id));
    ASSIGN_OR_RETURN(const storage::SubmitOutcome out, sub.Submit(job));
    ids.push_back(out.job.id);
  }
  progress.Report(
      "tiles", 0.0,
      StrCat(n, " tile sub-jobs for ", res.clusters.size(), " clusters"));

  // Wait for the tiles, running queued ones on this thread.
  const std::vector<std::string> tile_types = {kRepairTileKind};
  std::vector<storage::JobRecord> done(n);
  while (true) {
    if (cancel.IsCancelled()) {
      if (ParentCancelRequested(sub, parent_id)) CancelTiles(sub, ids);
      return absl::CancelledError("cancelled");
    }
    size_t succeeded = 0;
    double running_share = 0;
    for (size_t i = 0; i < n; ++i) {
      if (done[i].state == storage::JobState::kSucceeded) {
        ++succeeded;
        continue;
      }
      ASSIGN_OR_RETURN(storage::JobRecord j, sub.Get(ids[i]));
      if (j.state == storage::JobState::kFailed ||
          j.state == storage::JobState::kCancelled) {
        CancelTiles(sub, ids);
        return absl::FailedPreconditionError(StrCat(
            "tile ", i, " (job ", j.id, ") ",
            j.state == storage::JobState::kFailed ? "failed" : "was cancelled",
            j.error.empty() ? std::string() : StrCat(": ", j.error)));
      }
      if (j.state == storage::JobState::kSucceeded) {
        ++succeeded;
      } else if (j.state == storage::JobState::kRunning) {
        running_share += ProgressFraction(j);
      }
      done[i] = std::move(j);
    }
    progress.Report("tiles",
                    (static_cast<double>(succeeded) + running_share) /
                        static_cast<double>(std::max<size_t>(n, 1)),
                    StrCat(succeeded, " of ", n, " tiles done"));
    if (succeeded == n) break;
    if (!sub.RunOneQueued(tile_types)) sub.Wait(kPollMs);
  }
  res.stage_seconds.emplace_back("tiles", Seconds(stage));

  // Fan in: every tile's rows and viewpoints in cluster order.
  std::vector<repair::TileViewpoints> outs;
  for (size_t i = 0; i < n; ++i) {
    auto art = sub.GetArtifact(ids[i], kTileArtifact);
    if (!art.ok())
      return absl::FailedPreconditionError(
          StrCat("tile ", i, " (job ", ids[i], ") has no ", kTileArtifact, ": ",
                 art.status().message()));
    auto t = repair::TileViewpointsFromJson(art->data);
    if (!t.ok() || t->tile != static_cast<int>(i) ||
        t->clusters != tiles[i].clusters)
      return absl::DataLossError(StrCat(
          "tile ", i, " (job ", ids[i], ") wrote a ", kTileArtifact,
          " for other clusters or not readable: ",
          t.ok() ? std::string("clusters differ") : t.status().message()));
    outs.push_back(std::move(*t));
  }
  ASSIGN_OR_RETURN(
      repair::ViewpointPlan plan,
      repair::MergeTileViewpoints(static_cast<int>(res.clusters.size()), outs));
  res.table = std::move(plan.table);
  res.viewpoints = std::move(plan.viewpoints);
  res.unsafe_viewpoints_removed = plan.unsafe_viewpoints_removed;
  // The tiles' viewpoints are the end of the "tiles" stage: the surface
  // and route stages follow (the kind's stage order).
  progress.Report(
      "tiles", 1.0,
      StrCat(res.viewpoints.size(), " viewpoints from ", n, " tiles"));
  if (res.viewpoints.empty())
    return absl::FailedPreconditionError(
        "every viewpoint is inside the inflated scene");

  // Route once over the whole district (sec. 2.4-2.5): the legs between
  // tiles need the whole obstacle surface, and only it: the scene mesh,
  // its samples and the LiDAR normals were the tiles' work. The dsm
  // obstacle surface alone is the same mesh as BuildSceneSurface's
  // dilated one (BuildObstacleSurface), at a fraction of its time.
  const auto fan_in = Clock::now();
  stage = fan_in;
  ASSIGN_OR_RETURN(
      const geometry::TriangleMesh obstacles,
      repair::BuildObstacleSurface(in.cloud, params.surface,
                                   params.safety_distance_m, cancel, progress));
  ASSIGN_OR_RETURN(auto dilated_rc, visibility::RayCaster::Create(obstacles));
  if (cancel.IsCancelled()) return absl::CancelledError("cancelled");
  res.stage_seconds.emplace_back("surface", Seconds(stage));
  stage = Clock::now();
  ASSIGN_OR_RETURN(res.fleet, repair::RouteViewpoints(
                                  in.cloud, *dilated_rc, in.crs, res.viewpoints,
                                  params, cancel, progress));
  res.stage_seconds.emplace_back("route", Seconds(stage));
  res.flight_length_m = res.fleet.total_length_m;
  res.viewpoints = repair::ViewpointsInFlyingOrder(res.fleet, res.viewpoints);
  const double fan_in_s = Seconds(fan_in);

  ASSIGN_OR_RETURN(JobOutput out, RepairJobOutput(res, params, in.crs));
  v1::RepairResult* pr = out.result.mutable_repair();
  pr->set_tile_count(static_cast<int32_t>(n));
  pr->set_fan_in_seconds(fan_in_s);
  for (size_t i = 0; i < n; ++i) {
    v1::RepairTileRun* t = pr->add_tiles();
    t->set_tile(static_cast<int32_t>(i));
    t->set_job_id(ids[i]);
    t->set_cluster_count(static_cast<int32_t>(outs[i].clusters.size()));
    t->set_viewpoint_count(
        static_cast<int32_t>(outs[i].plan.viewpoints.size()));
    t->set_seconds(outs[i].seconds);
    t->set_cropped_points(outs[i].cropped_points);
    t->set_worker(outs[i].worker);
    t->set_attempt(done[i].attempt);
    t->set_setup_seconds(outs[i].setup_seconds);
  }
  return out;
}

namespace {

// The cloud of a tile: only the points in its crop box (city model CRS).
// A LAS/LAZ cloud in the city model's horizontal CRS is cropped while it
// streams from the payload; another is read whole, transformed and
// cropped.
absl::StatusOr<geometry::PointCloud> LoadTileCloud(const JobInput& input,
                                                   const repair::TileWork& tile,
                                                   const CancelToken& cancel,
                                                   ProgressSink& progress) {
  const std::string& path = input.payload_paths[kCloudRole];
  const storage::SceneRecord& scene = input.scenes[kCloudRole];
  const std::string& city_crs = input.scenes[0].crs;
  ASSIGN_OR_RETURN(const bool same,
                   geo::HorizontalCrsEquivalent(scene.crs, city_crs));
  progress.Report("load", 0.0, "reading the tile's part of the point cloud");
  if (same && (scene.format == "las" || scene.format == "laz"))
    return io::ReadLasFileInBox(path, tile.crop_min, tile.crop_max);
  ASSIGN_OR_RETURN(geometry::PointCloud all,
                   scene.format == "las" || scene.format == "laz"
                       ? io::ReadLasFile(path)
                       : pcl_adapter::ReadPointCloudFile(path, scene.format));
  ASSIGN_OR_RETURN(all, CloudInCityCrs(std::move(all), scene.crs, city_crs,
                                       cancel, progress));
  return repair::CropCloud(all, tile.crop_min, tile.crop_max);
}

absl::StatusOr<JobOutput> RunRepairTile(const JobInput& input,
                                        const repair::RepairParams& params,
                                        const CancelToken& cancel,
                                        ProgressSink& progress) {
  const auto t0 = Clock::now();
  const auto label = input.job->labels.find(kTileLabel);
  const std::optional<int64_t> parsed =
      label == input.job->labels.end() ? std::nullopt : ParseInt(label->second);
  if (!parsed || *parsed < 0 || *parsed > 1'000'000)
    return absl::InvalidArgumentError(StrCat(
        "a ", kRepairTileKind, " job needs a tile index label ", kTileLabel));
  if (!(params.tiling.tile_size_m > 0))
    return absl::InvalidArgumentError(
        StrCat("a ", kRepairTileKind, " job needs tile_size_m > 0"));
  const auto parent = input.job->labels.find(kParentLabel);
  if (parent == input.job->labels.end() || input.sub_jobs == nullptr)
    return absl::InvalidArgumentError(
        StrCat("a ", kRepairTileKind, " job needs its parent's id in ",
               kParentLabel, " and runs only in a worker"));
  const int index = static_cast<int>(*parsed);
  // The parent's clusters and ROIs for this tile: no city model, no
  // detection here.
  ASSIGN_OR_RETURN(
      const storage::Artifact art,
      input.sub_jobs->GetArtifact(parent->second, TileInputArtifact(index)));
  ASSIGN_OR_RETURN(const repair::TileInput ti,
                   repair::TileInputFromJson(art.data));
  if (ti.tile != index)
    return absl::DataLossError(StrCat("the input of tile ", index, " of job ",
                                      parent->second, " is tile ", ti.tile,
                                      "'s"));
  const repair::TileWork& tile = ti.work;
  repair::RepairResult res;
  repair::ExpandTileInput(ti, &res.detection, &res.clusters);
  ASSIGN_OR_RETURN(const geometry::PointCloud crop,
                   LoadTileCloud(input, tile, cancel, progress));
  if (cancel.IsCancelled()) return absl::CancelledError("cancelled");
  const double setup_s = Seconds(t0);
  progress.Report("surface", 0.0,
                  StrCat("tile ", index, ": ", tile.clusters.size(),
                         " clusters, ", crop.size(), " points"));
  ASSIGN_OR_RETURN(
      const repair::SceneSurface surface,
      repair::BuildSceneSurface(crop, params.surface, params.safety_distance_m,
                                cancel, progress));
  ASSIGN_OR_RETURN(auto scene_rc, visibility::RayCaster::Create(surface.scene));
  if (cancel.IsCancelled()) return absl::CancelledError("cancelled");
  ASSIGN_OR_RETURN(auto dilated_rc,
                   visibility::RayCaster::Create(surface.dilated));
  if (cancel.IsCancelled()) return absl::CancelledError("cancelled");
  progress.Report(
      "surface", 1.0,
      StrCat(surface.scene.triangles.size(), " scene + ",
             surface.dilated.triangles.size(), " obstacle triangles"));
  repair::TileViewpoints t;
  t.tile = index;
  t.clusters = tile.clusters;
  ASSIGN_OR_RETURN(t.plan,
                   repair::PlanClusterViewpoints(
                       crop, surface, *scene_rc, *dilated_rc, res.detection,
                       res.clusters, tile.clusters, params, cancel, progress));
  progress.Report("viewpoints", 1.0,
                  StrCat(t.plan.viewpoints.size(), " viewpoints"));
  t.cropped_points = static_cast<int64_t>(crop.size());
  t.worker = input.job->lease_owner;
  t.seconds = Seconds(t0);
  t.setup_seconds = setup_s;
  JobOutput out;
  v1::RepairResult* pr = out.result.mutable_repair();
  pr->set_roi_count(static_cast<int32_t>(ti.rois.size()));
  pr->set_cluster_count(static_cast<int32_t>(tile.clusters.size()));
  pr->set_viewpoint_count(static_cast<int32_t>(t.plan.viewpoints.size()));
  pr->set_unsafe_viewpoints_removed(t.plan.unsafe_viewpoints_removed);
  pr->set_tile_count(1);
  out.artifacts.push_back(
      {kTileArtifact, "application/json", repair::TileViewpointsToJson(t)});
  return out;
}

}  // namespace

JobKind RepairTileJobKind() {
  JobKind k;
  k.name = kRepairTileKind;
  // Shown as a repair job (its params are the parent's RepairParams); the
  // labels say which parent and tile.
  k.type = v1::JOB_TYPE_REPAIR;
  k.title = "One tile of a district repair (internal)";
  k.description =
      "Surface and viewpoints (paper 000 sec. 2.2-2.3) of the clusters one "
      "tile of a district repair owns; submitted by the parent job only.";
  k.roles = RepairSceneRoles();
  // A tile's time: its crop, its surface and its viewpoints.
  k.stages = {{"load", 10}, {"surface", 35}, {"viewpoints", 55}};
  return WithParams<v1::RepairParams, repair::RepairParams>(std::move(k),
                                                            RunRepairTile);
}

}  // namespace vantage::server
