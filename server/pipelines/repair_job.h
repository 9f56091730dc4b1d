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
JobKind RepairJobKind();

// The job result (a summary) and artifacts of a repair run: the mission,
// the ROIs (GeoJSON in WGS84 and in `crs`, RepairRois JSON) and the
// per-cluster table. InvalidArgument if an ROI vertex does not convert to
// WGS84.
absl::StatusOr<JobOutput> RepairJobOutput(const repair::RepairResult& result,
                                          const repair::RepairParams& params,
                                          const std::string& crs);

}  // namespace vantage::server
