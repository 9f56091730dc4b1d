#pragma once

#include "core/repair/repair_pipeline.h"
#include "server/pipelines/job_kind.h"

namespace vantage::server {

// The `repair` job (paper 000): a CITY_MODEL and a POINT_CLOUD scene in the
// same CRS -> ROIs, the per-cluster table, viewpoints and one
// collision-free mission. Artifacts: "mission/0", "rois.geojson",
// "rois.json" (RepairRois), "clusters.json" (RepairClusters).
JobKind RepairJobKind();

// The job result (a summary) and artifacts of a repair run: the mission,
// the ROIs (GeoJSON and RepairRois JSON) and the per-cluster table.
JobOutput RepairJobOutput(const repair::RepairResult& result,
                          const repair::RepairParams& params,
                          const std::string& crs);

}  // namespace vantage::server
