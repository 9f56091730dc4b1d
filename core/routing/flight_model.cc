#include "core/routing/flight_model.h"

#include <algorithm>
#include <cmath>
#include <limits>

#include "core/common/strings.h"
#include "core/routing/obstacle_cost.h"

namespace vantage::routing {

namespace {

constexpr double kPi = 3.14159265358979323846;

bool PositiveFinite(double x) { return std::isfinite(x) && x > 0; }

// |a - b| wrapped to [0, pi].
double AngleDiff(double a, double b) {
  double d = std::fmod(std::abs(a - b), 2 * kPi);
  if (d > kPi) d = 2 * kPi - d;
  return d;
}

}  // namespace

absl::Status ValidateFlightParams(const FlightParams& p) {
  if (!PositiveFinite(p.speed_m_s) || !PositiveFinite(p.vertical_speed_m_s) ||
      !PositiveFinite(p.acceleration_m_s2) ||
      !PositiveFinite(p.yaw_rate_rad_s) ||
      !PositiveFinite(p.gimbal_rate_rad_s)) {
    return absl::InvalidArgumentError(
        "flight model: speeds, acceleration and rotation rates must be "
        "positive and finite");
  }
  if (!(std::isfinite(p.hover_s) && p.hover_s >= 0) ||
      !(std::isfinite(p.capture_s) && p.capture_s >= 0)) {
    return absl::InvalidArgumentError(
        "flight model: hover_s and capture_s must be finite and >= 0");
  }
  return absl::OkStatus();
}

double LegProfile::DistanceAt(double t) const {
  if (t <= 0 || length_m <= 0) return 0;
  const double total = 2 * t_accel_s + t_cruise_s;
  if (t >= total) return length_m;
  if (t < t_accel_s) return 0.5 * accel_m_s2 * t * t;
  const double d_acc = 0.5 * accel_m_s2 * t_accel_s * t_accel_s;
  if (t < t_accel_s + t_cruise_s) return d_acc + cruise_m_s * (t - t_accel_s);
  const double r = total - t;
  return length_m - 0.5 * accel_m_s2 * r * r;
}

LegProfile StraightLegProfile(const Eigen::Vector3d& from,
                              const Eigen::Vector3d& to, double rotation_s,
                              const FlightParams& p) {
  LegProfile leg;
  const Eigen::Vector3d d = to - from;
  leg.length_m = d.norm();
  leg.rotation_s = std::max(0.0, rotation_s);
  if (leg.length_m > 0) {
    // Combined axis model: the along-line speed whose horizontal and
    // vertical components both stay within their limits.
    const double h = std::hypot(d.x(), d.y()) / leg.length_m;
    const double v = std::abs(d.z()) / leg.length_m;
    double vmax = std::numeric_limits<double>::infinity();
    if (h > 1e-12) vmax = std::min(vmax, p.speed_m_s / h);
    if (v > 1e-12) vmax = std::min(vmax, p.vertical_speed_m_s / v);
    leg.v_max_m_s = vmax;
    const double a = p.acceleration_m_s2;
    leg.accel_m_s2 = a;
    if (leg.length_m >= vmax * vmax / a) {  // trapezoid: reaches vmax
      leg.t_accel_s = vmax / a;
      leg.cruise_m_s = vmax;
      leg.t_cruise_s = (leg.length_m - vmax * vmax / a) / vmax;
    } else {  // triangle: brakes before reaching vmax
      leg.t_accel_s = std::sqrt(leg.length_m / a);
      leg.cruise_m_s = a * leg.t_accel_s;
      leg.t_cruise_s = 0;
    }
    leg.translation_s = 2 * leg.t_accel_s + leg.t_cruise_s;
  }
  leg.duration_s = std::max(leg.translation_s, leg.rotation_s);
  if (leg.translation_s > 0 && leg.rotation_s > leg.translation_s) {
    // Slow the whole profile down uniformly so that it ends with the turn:
    // s(t) = s0(k t), k < 1 (speeds scale by k, accelerations by k^2).
    const double k = leg.translation_s / leg.rotation_s;
    leg.t_accel_s /= k;
    leg.t_cruise_s /= k;
    leg.cruise_m_s *= k;
    leg.accel_m_s2 *= k * k;
  }
  return leg;
}

double RotationTime(std::optional<double> heading_a,
                    std::optional<double> pitch_a,
                    std::optional<double> heading_b,
                    std::optional<double> pitch_b, const FlightParams& p) {
  double t = 0;
  if (heading_a && heading_b)
    t = std::max(t, AngleDiff(*heading_a, *heading_b) / p.yaw_rate_rad_s);
  if (pitch_a && pitch_b)
    t = std::max(t, std::abs(*pitch_a - *pitch_b) / p.gimbal_rate_rad_s);
  return t;
}

double PolylineTime(const std::vector<Eigen::Vector3d>& path, double rotation_s,
                    const FlightParams& p) {
  double t = 0;
  for (size_t k = 1; k < path.size(); ++k)
    t += StraightLegProfile(path[k - 1], path[k], 0, p).translation_s;
  return std::max(t, rotation_s);
}

absl::StatusOr<FlightTimeCost> FlightTimeCost::Create(
    std::vector<FlightStop> stops, const FlightParams& params,
    const ObstacleAwareCost* paths) {
  if (absl::Status s = ValidateFlightParams(params); !s.ok()) return s;
  for (size_t i = 0; i < stops.size(); ++i) {
    const FlightStop& s = stops[i];
    if (!s.position.allFinite() || !std::isfinite(s.service_s) ||
        s.service_s < 0 || (s.heading_rad && !std::isfinite(*s.heading_rad)) ||
        (s.gimbal_pitch_rad && !std::isfinite(*s.gimbal_pitch_rad))) {
      return absl::InvalidArgumentError(StrCat(
          "flight stop ", i, ": non-finite value or negative service time"));
    }
  }
  if (paths != nullptr && paths->size() != static_cast<int>(stops.size())) {
    return absl::InvalidArgumentError(StrCat("flight time cost: ", stops.size(),
                                             " stops but the obstacle "
                                             "cost has ",
                                             paths->size()));
  }
  return FlightTimeCost(std::move(stops), params, paths);
}

double FlightTimeCost::LegTime(int i, int j) const {
  if (i == j) return 0;
  const FlightStop& a = stops_[static_cast<size_t>(i)];
  const FlightStop& b = stops_[static_cast<size_t>(j)];
  const double rot = RotationTime(a.heading_rad, a.gimbal_pitch_rad,
                                  b.heading_rad, b.gimbal_pitch_rad, params_);
  // Only detoured and infeasible legs are longer than the straight line;
  // the others are timed without building their path.
  if (paths_ != nullptr && paths_->Cost(i, j) > paths_->LowerBound(i, j)) {
    // No flyable path: the length penalty at cruise speed, so the solver
    // avoids it in time as it does in length.
    if (paths_->LegOutcome(i, j) == DetourOutcome::kInfeasible)
      return paths_->Cost(i, j) / params_.speed_m_s;
    return PolylineTime(paths_->LegPath(i, j), rot, params_);
  }
  return StraightLegProfile(a.position, b.position, rot, params_).duration_s;
}

double FlightTimeCost::Cost(int i, int j) const {
  if (i == j) return 0;
  return LegTime(i, j) + 0.5 * (stops_[static_cast<size_t>(i)].service_s +
                                stops_[static_cast<size_t>(j)].service_s);
}

Eigen::Vector3d TimedTrajectory::Piece::At(double t) const {
  const double tau = std::clamp(t, t0, t1) - t0;
  return p0 + v0 * tau + 0.5 * tau * tau * a;
}

Eigen::Vector3d TimedTrajectory::PositionAt(double t) const {
  if (points.empty()) return Eigen::Vector3d::Zero();
  if (pieces.empty() || t <= pieces.front().t0) return points.front().position;
  if (t >= pieces.back().t1) return points.back().position;
  // First piece ending at or after t.
  const auto it =
      std::lower_bound(pieces.begin(), pieces.end(), t,
                       [](const Piece& p, double x) { return p.t1 < x; });
  return it->At(t);
}

absl::StatusOr<TimedTrajectory> TimeParameterize(
    std::vector<TrajectoryPoint> points, const FlightParams& params) {
  if (absl::Status s = ValidateFlightParams(params); !s.ok()) return s;
  if (points.empty())
    return absl::InvalidArgumentError("time parameterisation of no points");
  for (size_t k = 0; k < points.size(); ++k) {
    const TrajectoryPoint& p = points[k];
    if (!p.position.allFinite() || !std::isfinite(p.hold_s) || p.hold_s < 0 ||
        (p.heading_rad && !std::isfinite(*p.heading_rad)) ||
        (p.gimbal_pitch_rad && !std::isfinite(*p.gimbal_pitch_rad))) {
      return absl::InvalidArgumentError(StrCat(
          "trajectory point ", k, ": non-finite value or negative hold"));
    }
  }
  TimedTrajectory tr;
  tr.points = std::move(points);
  const size_t n = tr.points.size();
  tr.arrival_s.resize(n);
  tr.departure_s.resize(n);
  // The pose the drone holds: carried forward over points without one (a
  // transit point keeps the previous heading; the turn happens on the leg
  // into the next posed point).
  std::optional<double> heading = tr.points[0].heading_rad;
  std::optional<double> pitch = tr.points[0].gimbal_pitch_rad;
  double t = 0;
  const auto hold = [&](size_t k) {
    tr.arrival_s[k] = t;
    const double h = tr.points[k].hold_s;
    if (h > 0) {
      TimedTrajectory::Piece pc;
      pc.t0 = t;
      pc.t1 = t + h;
      pc.p0 = tr.points[k].position;
      pc.leg = -static_cast<int>(k) - 1;
      tr.pieces.push_back(pc);
    }
    t += h;
    tr.departure_s[k] = t;
  };
  hold(0);
  for (size_t k = 0; k + 1 < n; ++k) {
    const TrajectoryPoint& a = tr.points[k];
    const TrajectoryPoint& b = tr.points[k + 1];
    const double rot =
        RotationTime(heading, pitch, b.heading_rad, b.gimbal_pitch_rad, params);
    if (b.heading_rad) heading = b.heading_rad;
    if (b.gimbal_pitch_rad) pitch = b.gimbal_pitch_rad;
    const LegProfile leg =
        StraightLegProfile(a.position, b.position, rot, params);
    tr.legs.push_back(leg);
    const int leg_index = static_cast<int>(k);
    if (leg.length_m <= 0) {
      if (leg.duration_s > 0) {  // turning on the spot
        TimedTrajectory::Piece pc;
        pc.t0 = t;
        pc.t1 = t + leg.duration_s;
        pc.p0 = a.position;
        pc.leg = leg_index;
        tr.pieces.push_back(pc);
      }
    } else {
      const Eigen::Vector3d u = (b.position - a.position) / leg.length_m;
      const double d_acc = 0.5 * leg.accel_m_s2 * leg.t_accel_s * leg.t_accel_s;
      TimedTrajectory::Piece acc, cruise, brake;
      acc.t0 = t;
      acc.t1 = t + leg.t_accel_s;
      acc.p0 = a.position;
      acc.a = leg.accel_m_s2 * u;
      acc.leg = leg_index;
      cruise.t0 = acc.t1;
      cruise.t1 = cruise.t0 + leg.t_cruise_s;
      cruise.p0 = a.position + d_acc * u;
      cruise.v0 = leg.cruise_m_s * u;
      cruise.leg = leg_index;
      brake.t0 = cruise.t1;
      brake.t1 = brake.t0 + leg.t_accel_s;
      brake.p0 = a.position + (d_acc + leg.cruise_m_s * leg.t_cruise_s) * u;
      brake.v0 = leg.cruise_m_s * u;
      brake.a = -leg.accel_m_s2 * u;
      brake.leg = leg_index;
      for (const auto& pc : {acc, cruise, brake})
        if (pc.t1 > pc.t0) tr.pieces.push_back(pc);
    }
    // Exactly contiguous in time (the sums above round differently).
    if (!tr.pieces.empty() && tr.pieces.back().leg == leg_index)
      tr.pieces.back().t1 = t + leg.duration_s;
    t += leg.duration_s;
    hold(k + 1);
  }
  return tr;
}

}  // namespace vantage::routing
