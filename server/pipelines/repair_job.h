#pragma once

#include "core/repair/repair_pipeline.h"
#include "server/pipelines/job_kind.h"

namespace vantage::server {

// The `repair` job (paper 000): a CITY_MODEL and a POINT_CLOUD scene ->
// ROIs, the per-cluster table, viewpoints and one collision-free mission.
// The job runs in the city model's CRS: a point cloud whose horizontal CRS
// agrees (EPSG:28992 with EPSG:7415) is used as it is, another is
// transformed horizontally with PROJ before the run (heights kept: both
// must be on the same vertical datum). Submitting scenes between which no
// transformation exists (LOCAL vs EPSG) or with two different stated
// vertical datums fails with FAILED_PRECONDITION naming both CRSs.
// Artifacts: "mission/0", "rois.geojson" (RFC 7946, WGS84; not for LOCAL
// scenes), "rois.scene-crs.geojson" (scene CRS, named `crs` member),
// "rois.json" (RepairRois), "clusters.json" (RepairClusters).
// With tile_size_m > 0 the job is a district job (docs/district.md): it
// fans out into `repair_tile` sub-jobs and routes their viewpoints once.
JobKind RepairJobKind();

// The repair job's scene roles (shared by its tile sub-jobs).
std::vector<SceneRole> RepairSceneRoles();

// A repair job's scenes, read and the cloud brought into the city model's
// CRS (CloudInCityCrs). Errors of the readers; Cancelled.
struct RepairScenes {
  io::CityModel model;
  geometry::PointCloud cloud;
  std::string crs;  // the city model's
};
absl::StatusOr<RepairScenes> LoadRepairScenes(const JobInput& input,
                                              const CancelToken& cancel,
                                              ProgressSink& progress);

// `cloud` (in `cloud_crs`) in the city model's CRS `city_crs`: unchanged
// when the horizontal CRSs agree (geo::HorizontalCrsEquivalent: AHN's
// EPSG:28992 with 3D BAG's EPSG:7415, the municipal pair), else every
// point's easting/northing transformed with PROJ, heights kept (the job's
// scene check refused differing vertical datums). FailedPrecondition when
// no transformation exists, InvalidArgument for a point PROJ cannot
// transform, Cancelled.
// FailedPrecondition unless a scene in `from` can be used in `to`: a
// horizontal transformation exists between them and their stated vertical
// datums agree (heights are not converted). The message names the scenes
// ("<what>'s CRS ... cannot be brought into <target>'s CRS ...: why"),
// `datum_hint` is appended to the datum refusal. Shared by the jobs that
// bring one scene into another's CRS (repair, reconstruct).
absl::Status CheckUsableInCrs(const std::string& from, const std::string& to,
                              std::string_view what, std::string_view target,
                              std::string_view datum_hint = "");

// Every point's easting/northing from `from` to `to` with PROJ, heights
// kept; InvalidArgument for a point PROJ cannot transform, Cancelled.
absl::Status TransformHorizontally(std::vector<Eigen::Vector3d>* points,
                                   const std::string& from,
                                   const std::string& to,
                                   const CancelToken& cancel);

absl::StatusOr<geometry::PointCloud> CloudInCityCrs(
    geometry::PointCloud cloud, const std::string& cloud_crs,
    const std::string& city_crs, const CancelToken& cancel,
    ProgressSink& progress);

// The job result (a summary) and artifacts of a repair run: the mission,
// the ROIs (GeoJSON in WGS84 and in `crs`, RepairRois JSON) and the
// per-cluster table. InvalidArgument if an ROI vertex does not convert to
// WGS84.
absl::StatusOr<JobOutput> RepairJobOutput(const repair::RepairResult& result,
                                          const repair::RepairParams& params,
                                          const std::string& crs);

}  // namespace vantage::server
