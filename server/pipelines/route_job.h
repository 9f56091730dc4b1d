#pragma once

#include "server/pipelines/job_kind.h"

namespace vantage::server {

// The `route` job: one WAYPOINTS scene in; a single-UAV route visiting every
// waypoint once (core/routing, options routing::RouteRequest) and its
// mission (artifact "mission/0") out.
JobKind RouteJobKind();

}  // namespace vantage::server
