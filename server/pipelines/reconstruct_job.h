#pragma once

#include "server/pipelines/job_kind.h"

namespace vantage::server {

// The `reconstruct` job (papers 001, 002, 003; docs/reconstruct.md): a
// CITY_MODEL or MESH target, optionally a prior flight's POINT_CLOUD (dense
// matching) and CAMERAS -> the fewest oblique/nadir views for a complete,
// precise reconstruction, scored next to three conventional patterns, and
// one mission per drone around the model inflated by the clearance.
// Prior scenes are brought into the target's CRS (horizontally, heights on
// the same datum, as `repair` does). Artifacts: "mission/<k>", "views.json",
// "samples.csv".
JobKind ReconstructJobKind();

}  // namespace vantage::server
