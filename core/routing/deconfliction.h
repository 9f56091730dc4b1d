#pragma once

// Deconfliction between drones (issue 8, "Deconfliction"): every drone's
// route is time-parameterised by the flight model (flight_model.h), the
// minimum separation of every pair is found in continuous time, and
// conflicts (closer than separation_m) are resolved by holding a drone at a
// waypoint and/or by flying transits at per-drone altitude layers.
//
// Closest approach: a TimedTrajectory is piecewise constant-acceleration,
// so on every time interval where both drones stay in one piece their
// relative position is r(t) = r0 + w t + c t^2 / 2 and |r|^2 is a quartic;
// its minimum is at an end of the interval or at a real root of the cubic
// r . r' = 0, which is found by bisection on the cubic's monotone pieces
// (split at the roots of its derivative): exact to rounding, no sampling.
//
// Where drones are outside their flight: a drone is parked on the ground at
// its first point before takeoff (the ground hold of TrajectoryPoint 0), at
// a kHome point while it holds there between sorties (battery swap), and at
// its last point after landing. A parked drone is an obstacle like a flying
// one (it is physically there), with one exception: a drone parked within
// separation_m of the other drone's own takeoff or landing point is on a
// shared takeoff site, whose ground layout is the crew's; there only the
// time both are airborne counts, so drones sharing a site are staggered
// (one holds on the ground while the other climbs away) instead of being
// declared in conflict for ever. Two parked drones never conflict.
//
// Resolution by holding (mode kHold): repeatedly take the earliest conflict
// of all pairs; delay the lower-priority drone (the higher index) at the
// last point it left before the conflict (its ground hold when that is the
// takeoff) by the smallest hold that lets it fly that leg and the hold at
// its end without a conflict with the other drone: stepping by 1 s up to
// max_hold_s, then bisection to 1 ms. If no such hold exists (e.g. the
// other drone is parked there after landing), the other drone is tried the
// same way; if neither works the conflict is unresolved and reported.
//
// Altitude layers (mode kAltitude): every leg from or to a kHome point
// (takeoff climb, returns, legs between sorties) is flown as a vertical
// climb to the drone's layer, a level transit, and a vertical descent.
// Drone k's layer is (k + 1) * separation_m above the highest non-home
// point of all drones, so layers are separation_m apart and above the
// survey work (the caller checks them against its obstacle scene). Survey
// waypoints never move (they are camera poses), so two drones imaging the
// same place at the same time stay in conflict: kUnresolved. kCombined
// flies transits at layers and resolves what remains by holding.
//
// Units: metres, seconds (time 0 = the common mission start). Thread
// safety: reentrant.

#include <Eigen/Core>
#include <limits>
#include <string>
#include <vector>

#include "absl/status/statusor.h"
#include "core/common/cancel.h"
#include "core/common/params.h"
#include "core/routing/flight_model.h"

namespace vantage::routing {

enum class DeconflictionMode { kHold, kAltitude, kCombined, kNone };

struct DeconflictionParams {
  double separation_m = 10.0;
  DeconflictionMode mode = DeconflictionMode::kHold;
  // Largest hold added at one point to resolve one conflict, seconds.
  double max_hold_s = 600.0;
  // Conflicts resolved, at most (each adds one hold).
  int max_rounds = 10000;

  template <typename V>
  void VisitParams(V& v) {
    v.Double("separation_m", separation_m,
             {.unit = "m",
              .min = 0,
              .max = 1000,
              .help = "minimum distance between drones at all times"});
    params::VisitEnum(
        v, "deconfliction", mode, kModeChoices,
        {.help = "how conflicts are resolved: hold at a waypoint, altitude "
                 "layers for transits, both (layers, then holds), or none "
                 "(report only)"});
    v.Double("deconfliction_max_hold_s", max_hold_s,
             {.unit = "s",
              .min = 0,
              .max = 86400,
              .help = "longest hold added at one waypoint per conflict"});
  }
  static constexpr params::Choice<DeconflictionMode> kModeChoices[] = {
      {"hold", DeconflictionMode::kHold},
      {"altitude", DeconflictionMode::kAltitude},
      {"combined", DeconflictionMode::kCombined},
      {"none", DeconflictionMode::kNone}};
};

// The closest approach of two drones.
struct ClosestApproach {
  double distance_m = std::numeric_limits<double>::infinity();
  double time_s = 0;
  Eigen::Vector3d position_a = Eigen::Vector3d::Zero();
  Eigen::Vector3d position_b = Eigen::Vector3d::Zero();
};

// Closest approach of `a` and `b` over all time under the parking rules
// above (`separation_m` defines the shared-site exception). Infinite
// distance when no time counts (e.g. both always parked).
ClosestApproach MinSeparation(const TimedTrajectory& a,
                              const TimedTrajectory& b, double separation_m);

// The earliest time at which `a` and `b` are closer than separation_m
// (under the same rules), or a negative value when never.
double FirstConflictTime(const TimedTrajectory& a, const TimedTrajectory& b,
                         double separation_m);

enum class PairOutcome {
  kSeparated,   // never closer than separation_m, before or after
  kResolved,    // in conflict before, separated after
  kUnresolved,  // still closer than separation_m after
};

struct PairSeparation {
  int a = 0, b = 0;  // drone indices, a < b
  ClosestApproach before, after;
  PairOutcome outcome = PairOutcome::kSeparated;
};

enum class DeconflictionOutcome {
  kNoConflict,    // nothing to resolve
  kResolved,      // conflicts found and all resolved
  kUnresolved,    // some conflict remains (see message and pairs)
  kNotAttempted,  // mode kNone and conflicts found: reported only
};

struct DeconflictionResult {
  DeconflictionOutcome outcome = DeconflictionOutcome::kNoConflict;
  // Per drone, after resolution: the flown points (altitude layers insert
  // kTransit points) with their holds, and their timing.
  std::vector<TimedTrajectory> trajectories;
  // Per drone: the hold added at each point of trajectories[k].points,
  // seconds (point 0: the ground hold before takeoff).
  std::vector<std::vector<double>> added_hold_s;
  // Every pair a < b, in (a, b) order.
  std::vector<PairSeparation> pairs;
  int holds_added = 0;
  // The first unresolved conflict (drones, time, places), empty otherwise.
  std::string message;
};

// Deconflicts the drones whose flown sequences are `drones` (each: home
// first, kHome points where it lands, holds = service times). InvalidArgument
// for bad params or points (as TimeParameterize); Cancelled when cancelled.
absl::StatusOr<DeconflictionResult> Deconflict(
    const std::vector<std::vector<TrajectoryPoint>>& drones,
    const FlightParams& flight, const DeconflictionParams& params,
    const CancelToken& cancel);

// The altitude-layer rewrite of one drone's sequence (mode kAltitude):
// legs from or to kHome points climb vertically to `layer_z`, fly level and
// descend vertically. Other legs are unchanged.
std::vector<TrajectoryPoint> LayerTransits(
    const std::vector<TrajectoryPoint>& points, double layer_z);

}  // namespace vantage::routing
