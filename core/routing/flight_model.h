#pragma once

// Flight-time model of a multirotor flying a photo survey (issue 8, "Cost
// model"), and the timed trajectory it implies (for ETAs and the
// deconfliction of core/routing/deconfliction.h).
//
// Model (all SI: metres, seconds, radians):
// - Every waypoint is a full stop (the usual photo-survey behaviour: the
//   drone stops, hovers, photographs, goes on), so a leg is flown along its
//   straight line from rest to rest.
// - Combined axis model: the along-line speed limit is the largest speed
//   whose horizontal component stays within speed_m_s and whose vertical
//   component stays within vertical_speed_m_s; the magnitude of the
//   acceleration is limited by acceleration_m_s2. The along-line profile is
//   trapezoidal (accelerate, cruise, decelerate) or, on legs too short to
//   reach the limit, triangular. A pure climb is limited by the vertical
//   speed, a level leg by the horizontal one, a slanted leg by whichever
//   component saturates first.
// - Rotation: yaw (heading) and gimbal pitch turn at yaw_rate and
//   gimbal_rate, concurrently, during the leg (PX4 and ArduPilot track the
//   yaw setpoint while flying; DJI and Litchi interpolate heading between
//   waypoints). A leg takes max(translation time, rotation time); when the
//   rotation is the longer, the translation profile is slowed down uniformly
//   (time-scaled) to end with it. Heading differences are wrapped to
//   [0, pi], so the leg time is symmetric in i and j.
// - Service: every survey waypoint costs hover_s + capture_s after arrival
//   (the rotation is already done: the photo is taken in the pose). Costs
//   for a FleetProblem fold the service into the legs as (s_i + s_j) / 2
//   (core/routing/fleet.h), so closed routes sum every service once.
//
// Energy / range: the range limit is a flown length (metres, the
// FleetProblem's range_cost = a length CostModel); no battery energy model
// here.

#include <Eigen/Core>
#include <optional>
#include <vector>

#include "absl/status/statusor.h"
#include "core/common/params.h"
#include "core/routing/cost_model.h"

namespace vantage::routing {

class ObstacleAwareCost;

struct FlightParams {
  double speed_m_s = 8.0;
  double vertical_speed_m_s = 3.0;
  double acceleration_m_s2 = 2.0;
  double hover_s = 1.0;
  double capture_s = 0.5;
  double yaw_rate_rad_s = 60.0 * params::kDegToRad;
  double gimbal_rate_rad_s = 90.0 * params::kDegToRad;

  template <typename V>
  void VisitParams(V& v) {
    v.Double("speed_m_s", speed_m_s,
             {.unit = "m/s",
              .min = 0,
              .max = 50,
              .min_exclusive = true,
              .help = "horizontal cruise speed between waypoints"});
    v.Double("vertical_speed_m_s", vertical_speed_m_s,
             {.unit = "m/s",
              .min = 0,
              .max = 20,
              .min_exclusive = true,
              .help = "largest climb/descent speed"});
    v.Double("acceleration_m_s2", acceleration_m_s2,
             {.unit = "m/s^2",
              .min = 0,
              .max = 20,
              .min_exclusive = true,
              .help = "acceleration and braking at every waypoint stop"});
    v.Double("hover_s", hover_s,
             {.unit = "s",
              .min = 0,
              .max = 600,
              .help = "hover at each survey waypoint before the photo"});
    v.Double("capture_s", capture_s,
             {.unit = "s",
              .min = 0,
              .max = 60,
              .help = "time to take a photo at each survey waypoint"});
    v.Double("yaw_rate_deg_s", yaw_rate_rad_s,
             {.unit = "deg/s",
              .scale = params::kDegToRad,
              .min = 0,
              .max = 720,
              .min_exclusive = true,
              .help = "heading rotation rate (during the leg)"});
    v.Double("gimbal_rate_deg_s", gimbal_rate_rad_s,
             {.unit = "deg/s",
              .scale = params::kDegToRad,
              .min = 0,
              .max = 720,
              .min_exclusive = true,
              .help = "gimbal pitch rotation rate (during the leg)"});
  }

  // Service time of one survey waypoint, seconds.
  double SurveyServiceS() const { return hover_s + capture_s; }
};

// InvalidArgument unless every rate is > 0 and finite and the times >= 0.
absl::Status ValidateFlightParams(const FlightParams& p);

// The along-line motion of one straight leg from rest to rest.
struct LegProfile {
  double length_m = 0;
  double v_max_m_s = 0;      // along-line speed limit of the leg's direction
  double accel_m_s2 = 0;     // along-line acceleration (after time scaling)
  double cruise_m_s = 0;     // top speed reached (after time scaling)
  double t_accel_s = 0;      // duration of the acceleration (= braking) phase
  double t_cruise_s = 0;     // duration at cruise_m_s
  double translation_s = 0;  // unscaled 2 * t_accel + t_cruise
  double rotation_s = 0;     // yaw/gimbal time
  double duration_s = 0;     // max(translation_s, rotation_s)
  // Distance along the line at time t in [0, duration_s] from the start.
  double DistanceAt(double t) const;
};

// The profile of a straight leg `from` -> `to`, with the heading/pitch
// change `rotation_s` seconds long (0: none).
LegProfile StraightLegProfile(const Eigen::Vector3d& from,
                              const Eigen::Vector3d& to, double rotation_s,
                              const FlightParams& p);

// Time to turn between two poses: max(yaw, pitch) time with the heading
// difference wrapped to [0, pi]. A missing heading or pitch on either side
// costs nothing for that axis.
double RotationTime(std::optional<double> heading_a,
                    std::optional<double> pitch_a,
                    std::optional<double> heading_b,
                    std::optional<double> pitch_b, const FlightParams& p);

// Seconds to fly the polyline `path` (stopping at every vertex) while
// turning by `rotation_s`: max(sum of segment times, rotation_s), which is
// symmetric under reversal. (TimeParameterize turns on the last segment
// into the posed point instead; the two differ only when the turn outlasts
// that segment, which a detour's segments rarely allow.)
double PolylineTime(const std::vector<Eigen::Vector3d>& path, double rotation_s,
                    const FlightParams& p);

// One node of a FlightTimeCost.
struct FlightStop {
  Eigen::Vector3d position = Eigen::Vector3d::Zero();  // metres
  // Radians clockwise from grid north; unset: the drone may fly any
  // heading (e.g. a takeoff site).
  std::optional<double> heading_rad;
  // Radians, 0 horizontal, -pi/2 down; unset: no gimbal target.
  std::optional<double> gimbal_pitch_rad;
  // Seconds spent at the stop after arrival (FlightParams::SurveyServiceS()
  // for a survey waypoint, 0 for a takeoff site).
  double service_s = 0;
};

// Flight time between stops, seconds: leg time (above) plus
// (service_i + service_j) / 2; 0 on the diagonal. Symmetric.
//
// With `paths` (not owned, must outlive this object, same node indices),
// a leg is flown along paths->LegPath(i, j) (the obstacle-avoiding detour:
// the drone stops at every detour vertex) instead of the straight line; a
// leg without a detour (DetourOutcome::kInfeasible) costs its length
// penalty (ObstacleCostOptions) at cruise speed.
//
// Thread safety: Cost() is const and safe to call concurrently (as the
// wrapped ObstacleAwareCost's).
class FlightTimeCost final : public CostModel {
 public:
  // InvalidArgument for bad params, a non-finite position or a negative
  // service time, or when `paths` has another size.
  static absl::StatusOr<FlightTimeCost> Create(
      std::vector<FlightStop> stops, const FlightParams& params,
      const ObstacleAwareCost* paths = nullptr);

  int size() const override { return static_cast<int>(stops_.size()); }
  double Cost(int i, int j) const override;
  // The leg alone (no service), seconds.
  double LegTime(int i, int j) const;
  const std::vector<FlightStop>& stops() const { return stops_; }
  const FlightParams& params() const { return params_; }

 private:
  FlightTimeCost(std::vector<FlightStop> stops, const FlightParams& params,
                 const ObstacleAwareCost* paths)
      : stops_(std::move(stops)), params_(params), paths_(paths) {}
  std::vector<FlightStop> stops_;
  FlightParams params_;
  const ObstacleAwareCost* paths_;
};

// kHome: the takeoff/landing position on the ground (first and last point
// of a mission, and between sorties); a hold there is time parked on the
// ground. kSurvey: a camera pose (never moved by deconfliction). kTransit:
// a point flown through (obstacle detour, climb, altitude layer).
enum class TrajectoryRole { kHome, kSurvey, kTransit };

// One vertex of a drone's flown sequence for TimeParameterize.
struct TrajectoryPoint {
  TrajectoryRole role = TrajectoryRole::kSurvey;
  Eigen::Vector3d position = Eigen::Vector3d::Zero();  // metres
  std::optional<double> heading_rad;                   // as FlightStop
  std::optional<double> gimbal_pitch_rad;              // as FlightStop
  // Seconds held here after arrival (service and any deconfliction hold).
  // On the first point: the wait on the ground before takeoff.
  double hold_s = 0;
};

// A drone's timed flight: piecewise constant-acceleration motion.
// Time 0 is the common mission start (every drone's clock); the drone
// leaves points.front() at departure_s[0] (= hold_s of the first point,
// the ground hold) and arrives at points.back() at arrival_s.back().
// Before departure_s[0] it is at points.front(), after arrival_s.back() at
// points.back() (landed: see deconfliction.h for how parked drones count).
struct TimedTrajectory {
  // A piece of constant acceleration: p(t) = p0 + v0 tau + a tau^2 / 2,
  // tau = t - t0, t in [t0, t1]. Hovers are pieces with v0 = a = 0.
  struct Piece {
    double t0 = 0, t1 = 0;
    Eigen::Vector3d p0 = Eigen::Vector3d::Zero();
    Eigen::Vector3d v0 = Eigen::Vector3d::Zero();
    Eigen::Vector3d a = Eigen::Vector3d::Zero();
    // The leg this piece belongs to (leg k flies points[k] -> points[k+1]),
    // or -(k + 1) while holding at points[k].
    int leg = 0;
    Eigen::Vector3d At(double t) const;
  };

  std::vector<TrajectoryPoint> points;
  std::vector<double> arrival_s;    // per point; arrival_s[0] = 0
  std::vector<double> departure_s;  // arrival_s + hold_s
  std::vector<LegProfile> legs;     // legs[k]: points[k] -> points[k+1]
  std::vector<Piece> pieces;        // in time order, contiguous
  double start_s() const { return departure_s.empty() ? 0 : departure_s[0]; }
  double end_s() const { return arrival_s.empty() ? 0 : arrival_s.back(); }

  // Position at time t (clamped to the first/last point outside the
  // flight).
  Eigen::Vector3d PositionAt(double t) const;
};

// Times `points` with the leg model above: arrivals, departures, pieces.
// InvalidArgument for bad params, fewer than one point, non-finite values
// or negative holds.
absl::StatusOr<TimedTrajectory> TimeParameterize(
    std::vector<TrajectoryPoint> points, const FlightParams& params);

}  // namespace vantage::routing
