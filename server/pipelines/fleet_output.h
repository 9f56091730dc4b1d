#pragma once

// What every job that flies (route, repair, ...) returns about its fleet:
// the FleetSummary of its result and one mission artifact per drone.

#include <string>

#include "absl/status/status.h"
#include "core/mission/fleet_missions.h"
#include "server/job_pipeline.h"
#include "vantage/v1/job.pb.h"

namespace vantage::server {

void FleetSummaryToProto(const mission::FleetMissions& fm,
                         const std::string& planning_crs,
                         v1::FleetSummary* out);

// Artifacts "mission/<k>" (the vantage mission JSON) for every drone, and
// the result's mission_count.
absl::Status AddMissionArtifacts(const mission::FleetMissions& fm,
                                 JobOutput* out);

}  // namespace vantage::server
