#pragma once

#include "absl/status/status.h"
#include "server/job_pipeline.h"
#include "vantage/v1/job.pb.h"

namespace vantage::server {

// Checks a repair job's params at submit: InvalidArgument naming the field.
absl::Status ValidateRepairParams(const v1::RepairParams& params);

// The `repair` job (paper 000): a CITY_MODEL and a LAS POINT_CLOUD scene in
// the same CRS -> ROIs, the per-cluster table, viewpoints and one
// collision-free mission (artifacts "mission/0" and "rois.geojson").
absl::StatusOr<JobOutput> RunRepairJob(const JobInput& input, const CancelToken& cancel,
                                       ProgressSink& progress);

}  // namespace vantage::server
