#pragma once

#include "absl/status/status.h"
#include "server/job_pipeline.h"
#include "vantage/v1/job.pb.h"

namespace vantage::server {

// Checks a route job's params at submit: InvalidArgument naming the field.
absl::Status ValidateRouteParams(const v1::RouteParams& params);

// The `route` job: one WAYPOINTS scene in; a single-UAV route visiting every
// waypoint once (core/routing) and its mission (artifact "mission/0") out.
absl::StatusOr<JobOutput> RunRouteJob(const JobInput& input,
                                      const CancelToken& cancel,
                                      ProgressSink& progress);

}  // namespace vantage::server
