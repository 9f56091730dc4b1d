#include "core/routing/deconfliction.h"

#include <algorithm>
#include <cmath>
#include <optional>

#include "core/common/status_macros.h"
#include "core/common/strings.h"

namespace vantage::routing {

namespace {

// A piece of a trajectory extended over [0, horizon]: the flight's pieces
// plus parked pieces before takeoff and after landing.
struct XPiece {
  double t0 = 0, t1 = 0;
  Eigen::Vector3d p0 = Eigen::Vector3d::Zero();
  Eigen::Vector3d v0 = Eigen::Vector3d::Zero();
  Eigen::Vector3d a = Eigen::Vector3d::Zero();
  bool parked = false;
  Eigen::Vector3d At(double t) const {
    const double tau = t - t0;
    return p0 + v0 * tau + 0.5 * tau * tau * a;
  }
  Eigen::Vector3d VelocityAt(double t) const { return v0 + (t - t0) * a; }
};

std::vector<XPiece> Extend(const TimedTrajectory& tr, double horizon) {
  std::vector<XPiece> out;
  if (tr.points.empty()) return out;
  const size_t n = tr.points.size();
  double t = 0;
  for (const auto& pc : tr.pieces) {
    if (pc.t0 > t) {  // a rounding gap: stay where the last piece ended
      const Eigen::Vector3d at =
          out.empty() ? tr.points.front().position : out.back().At(t);
      out.push_back({t, pc.t0, at, {0, 0, 0}, {0, 0, 0}, out.empty()});
    }
    XPiece x{pc.t0, pc.t1, pc.p0, pc.v0, pc.a, false};
    if (pc.leg < 0) {
      const size_t k = static_cast<size_t>(-pc.leg - 1);
      x.parked =
          k == 0 || k + 1 == n || tr.points[k].role == TrajectoryRole::kHome;
    }
    out.push_back(x);
    t = pc.t1;
  }
  if (t < horizon || out.empty()) {
    out.push_back({t,
                   std::max(t, horizon),
                   tr.points.back().position,
                   {0, 0, 0},
                   {0, 0, 0},
                   true});
  }
  return out;
}

// Roots of 3 c3 x^2 + 2 c2 x + c1 (the derivative of the cubic) in (0, T).
void DerivativeRoots(double c3, double c2, double c1, double T,
                     std::vector<double>* out) {
  const double qa = 3 * c3, qb = 2 * c2, qc = c1;
  if (qa == 0) {
    if (qb != 0) {
      const double x = -qc / qb;
      if (x > 0 && x < T) out->push_back(x);
    }
    return;
  }
  const double disc = qb * qb - 4 * qa * qc;
  if (disc < 0) return;
  // The cancellation-free pair of roots.
  const double q = -0.5 * (qb + std::copysign(std::sqrt(disc), qb));
  const double r1 = q / qa;
  if (r1 > 0 && r1 < T) out->push_back(r1);
  if (q != 0) {
    const double r2 = qc / q;
    if (r2 > 0 && r2 < T) out->push_back(r2);
  }
}

// Relative motion r(tau) = r0 + w tau + c tau^2 / 2 on [0, T].
struct Relative {
  Eigen::Vector3d r0, w, c;
  double T;
  Eigen::Vector3d At(double tau) const {
    return r0 + w * tau + 0.5 * tau * tau * c;
  }
  double Dist2(double tau) const { return At(tau).squaredNorm(); }
  // The breakpoints of |r|^2: 0, T and the real roots in (0, T) of
  // (|r|^2)' / 2 = r . r', a cubic, sorted. |r|^2 is monotone between
  // consecutive breakpoints.
  std::vector<double> Breakpoints() const {
    const double c3 = 0.5 * c.dot(c);
    const double c2 = 1.5 * w.dot(c);
    const double c1 = r0.dot(c) + w.dot(w);
    const double c0 = r0.dot(w);
    const auto g = [&](double x) { return ((c3 * x + c2) * x + c1) * x + c0; };
    std::vector<double> cuts = {0.0, T};
    DerivativeRoots(c3, c2, c1, T, &cuts);
    std::sort(cuts.begin(), cuts.end());
    std::vector<double> out = cuts;
    for (size_t k = 1; k < cuts.size(); ++k) {
      double lo = cuts[k - 1], hi = cuts[k];
      double glo = g(lo), ghi = g(hi);
      if (glo == 0 || ghi == 0 || (glo < 0) == (ghi < 0)) continue;
      // g is monotone on [lo, hi]: bisection converges to its one root.
      for (int it = 0; it < 200 && hi - lo > 1e-12 * std::max(1.0, T); ++it) {
        const double mid = 0.5 * (lo + hi);
        const double gm = g(mid);
        if ((gm < 0) == (glo < 0)) {
          lo = mid;
          glo = gm;
        } else {
          hi = mid;
        }
      }
      out.push_back(0.5 * (lo + hi));
    }
    std::sort(out.begin(), out.end());
    return out;
  }
};

// Whether the pair counts at this overlap under the parking rules.
bool Counts(const XPiece& pa, const XPiece& pb, const TimedTrajectory& a,
            const TimedTrajectory& b, double sep) {
  if (pa.parked && pb.parked) return false;
  const auto at_site_of = [sep](const XPiece& p, const TimedTrajectory& other) {
    return (p.p0 - other.points.front().position).norm() < sep ||
           (p.p0 - other.points.back().position).norm() < sep;
  };
  if (pa.parked && at_site_of(pa, b)) return false;
  if (pb.parked && at_site_of(pb, a)) return false;
  return true;
}

// Calls f(pa, pb, lo, hi) for every overlap of the two extended timelines,
// in time order, until f returns true.
template <typename F>
void Sweep(const std::vector<XPiece>& A, const std::vector<XPiece>& B, F f) {
  size_t i = 0, j = 0;
  while (i < A.size() && j < B.size()) {
    const double lo = std::max(A[i].t0, B[j].t0);
    const double hi = std::min(A[i].t1, B[j].t1);
    if (hi >= lo && f(A[i], B[j], lo, hi)) return;
    if (A[i].t1 < B[j].t1) {
      ++i;
    } else if (B[j].t1 < A[i].t1) {
      ++j;
    } else {
      ++i;
      ++j;
    }
  }
}

Relative MakeRelative(const XPiece& pa, const XPiece& pb, double lo,
                      double hi) {
  return {pa.At(lo) - pb.At(lo), pa.VelocityAt(lo) - pb.VelocityAt(lo),
          pa.a - pb.a, hi - lo};
}

std::vector<TrajectoryPoint> WithHolds(const std::vector<TrajectoryPoint>& p,
                                       const std::vector<double>& added) {
  std::vector<TrajectoryPoint> out = p;
  for (size_t k = 0; k < out.size(); ++k) out[k].hold_s += added[k];
  return out;
}

std::string Where(const Eigen::Vector3d& p) {
  return StrCat("(", p.x(), ", ", p.y(), ", ", p.z(), ")");
}

}  // namespace

ClosestApproach MinSeparation(const TimedTrajectory& a,
                              const TimedTrajectory& b, double separation_m) {
  ClosestApproach best;
  if (a.points.empty() || b.points.empty()) return best;
  const double horizon = std::max(a.end_s(), b.end_s());
  const auto A = Extend(a, horizon), B = Extend(b, horizon);
  Sweep(A, B, [&](const XPiece& pa, const XPiece& pb, double lo, double hi) {
    if (!Counts(pa, pb, a, b, separation_m)) return false;
    const Relative rel = MakeRelative(pa, pb, lo, hi);
    for (const double tau : rel.Breakpoints()) {
      const double d = std::sqrt(rel.Dist2(tau));
      if (d < best.distance_m) {
        best.distance_m = d;
        best.time_s = lo + tau;
        best.position_a = pa.At(lo + tau);
        best.position_b = pb.At(lo + tau);
      }
    }
    return false;
  });
  return best;
}

double FirstConflictTime(const TimedTrajectory& a, const TimedTrajectory& b,
                         double separation_m) {
  double found = -1;
  if (a.points.empty() || b.points.empty()) return found;
  const double horizon = std::max(a.end_s(), b.end_s());
  const auto A = Extend(a, horizon), B = Extend(b, horizon);
  const double s2 = separation_m * separation_m;
  Sweep(A, B, [&](const XPiece& pa, const XPiece& pb, double lo, double hi) {
    if (!Counts(pa, pb, a, b, separation_m)) return false;
    const Relative rel = MakeRelative(pa, pb, lo, hi);
    const std::vector<double> cuts = rel.Breakpoints();
    if (rel.Dist2(cuts.front()) < s2) {
      found = lo + cuts.front();
      return true;
    }
    for (size_t k = 1; k < cuts.size(); ++k) {
      if (rel.Dist2(cuts[k]) >= s2) continue;
      // Monotone (decreasing) on [cuts[k-1], cuts[k]]: the crossing.
      double u = cuts[k - 1], v = cuts[k];
      for (int it = 0; it < 200 && v - u > 1e-9; ++it) {
        const double m = 0.5 * (u + v);
        if (rel.Dist2(m) < s2) {
          v = m;
        } else {
          u = m;
        }
      }
      found = lo + v;
      return true;
    }
    return false;
  });
  return found;
}

std::vector<TrajectoryPoint> LayerTransits(
    const std::vector<TrajectoryPoint>& points, double layer_z) {
  std::vector<TrajectoryPoint> out;
  for (size_t k = 0; k < points.size(); ++k) {
    out.push_back(points[k]);
    if (k + 1 == points.size()) break;
    const TrajectoryPoint& a = points[k];
    const TrajectoryPoint& b = points[k + 1];
    const bool ha = a.role == TrajectoryRole::kHome;
    const bool hb = b.role == TrajectoryRole::kHome;
    if (ha == hb) continue;  // survey work, or parked between sorties
    TrajectoryPoint up, over;
    up.role = over.role = TrajectoryRole::kTransit;
    up.position = Eigen::Vector3d(a.position.x(), a.position.y(), layer_z);
    over.position = Eigen::Vector3d(b.position.x(), b.position.y(), layer_z);
    out.push_back(up);
    out.push_back(over);
  }
  return out;
}

absl::StatusOr<DeconflictionResult> Deconflict(
    const std::vector<std::vector<TrajectoryPoint>>& drones,
    const FlightParams& flight, const DeconflictionParams& params,
    const CancelToken& cancel) {
  RETURN_IF_ERROR(params::ValidateParams(params));
  if (params.max_rounds < 0)
    return absl::InvalidArgumentError("max_rounds must be >= 0");
  const size_t m = drones.size();
  const double sep = params.separation_m;
  DeconflictionResult res;

  std::vector<TimedTrajectory> before;
  for (size_t k = 0; k < m; ++k) {
    if (drones[k].empty())
      return absl::InvalidArgumentError(StrCat("drone ", k, " has no points"));
    ASSIGN_OR_RETURN(TimedTrajectory tr, TimeParameterize(drones[k], flight));
    before.push_back(std::move(tr));
  }

  // Altitude layers for transits.
  std::vector<std::vector<TrajectoryPoint>> base = drones;
  const bool layers = params.mode == DeconflictionMode::kAltitude ||
                      params.mode == DeconflictionMode::kCombined;
  if (layers) {
    double top = -std::numeric_limits<double>::infinity();
    for (const auto& d : drones)
      for (const auto& p : d)
        if (p.role != TrajectoryRole::kHome)
          top = std::max(top, p.position.z());
    if (std::isfinite(top)) {
      for (size_t k = 0; k < m; ++k) {
        base[k] =
            LayerTransits(drones[k], top + static_cast<double>(k + 1) * sep);
      }
    }
  }
  res.added_hold_s.resize(m);
  std::vector<TimedTrajectory> cur(m);
  for (size_t k = 0; k < m; ++k) {
    res.added_hold_s[k].assign(base[k].size(), 0.0);
    ASSIGN_OR_RETURN(cur[k], TimeParameterize(base[k], flight));
  }

  const bool hold = params.mode == DeconflictionMode::kHold ||
                    params.mode == DeconflictionMode::kCombined;
  for (int round = 0; hold && round < params.max_rounds; ++round) {
    if (cancel.IsCancelled()) return absl::CancelledError("cancelled");
    // The earliest conflict of all pairs.
    double tc = -1;
    size_t ca = 0, cb = 0;
    for (size_t a = 0; a < m; ++a) {
      for (size_t b = a + 1; b < m; ++b) {
        const double t = FirstConflictTime(cur[a], cur[b], sep);
        if (t >= 0 && (tc < 0 || t < tc)) {
          tc = t;
          ca = a;
          cb = b;
        }
      }
    }
    if (tc < 0) break;
    bool fixed = false;
    // Lower priority (higher index) first, then the other.
    for (const auto& order : {std::pair{cb, ca}, std::pair{ca, cb}}) {
      const size_t d = order.first, o = order.second;
      const TimedTrajectory& tr = cur[d];
      const size_t n = tr.points.size();
      if (tc < tr.departure_s[0] || n < 2) continue;  // parked: no help
      size_t k = 0;
      while (k + 1 < n && tr.departure_s[k + 1] <= tc) ++k;
      if (k + 1 >= n) continue;  // landed: waiting does not move it
      std::vector<double> added = res.added_hold_s[d];
      const double base_hold = added[k];
      const auto ok = [&](double delta) -> absl::StatusOr<bool> {
        added[k] = base_hold + delta;
        ASSIGN_OR_RETURN(TimedTrajectory t2,
                         TimeParameterize(WithHolds(base[d], added), flight));
        const double t = FirstConflictTime(t2, cur[o], sep);
        return t < 0 || t > t2.departure_s[k + 1];
      };
      // Stepping by 1 s finds a working hold, bisection its smallest value
      // to 1 ms (the conflict-free holds need not form one interval, so
      // this is the smallest on the step grid's first working step).
      constexpr double kStep = 1.0;
      double lo = 0, hi = -1;
      // The last step is max_hold_s itself.
      for (double delta = std::min(kStep, params.max_hold_s);;
           delta = std::min(delta + kStep, params.max_hold_s)) {
        ASSIGN_OR_RETURN(const bool pass, ok(delta));
        if (pass) {
          hi = delta;
          break;
        }
        lo = delta;
        if (delta >= params.max_hold_s) break;
        if (cancel.IsCancelled()) return absl::CancelledError("cancelled");
      }
      if (hi < 0) continue;
      while (hi - lo > 1e-3) {
        const double mid = 0.5 * (lo + hi);
        ASSIGN_OR_RETURN(const bool pass, ok(mid));
        (pass ? hi : lo) = mid;
      }
      added[k] = base_hold + hi;
      res.added_hold_s[d] = added;
      ASSIGN_OR_RETURN(cur[d],
                       TimeParameterize(WithHolds(base[d], added), flight));
      ++res.holds_added;
      fixed = true;
      break;
    }
    if (!fixed) {
      const ClosestApproach c = MinSeparation(cur[ca], cur[cb], sep);
      res.message = StrCat(
          "drones ", ca, " and ", cb, " come closer than ", sep,
          " m at t = ", tc, " s and no hold of at most ", params.max_hold_s,
          " s resolves it (closest ", c.distance_m, " m at t = ", c.time_s,
          " s, at ", Where(c.position_a), " and ", Where(c.position_b), ")");
      break;
    }
  }

  bool any_before = false, any_after = false;
  for (size_t a = 0; a < m; ++a) {
    for (size_t b = a + 1; b < m; ++b) {
      PairSeparation ps;
      ps.a = static_cast<int>(a);
      ps.b = static_cast<int>(b);
      ps.before = MinSeparation(before[a], before[b], sep);
      ps.after = MinSeparation(cur[a], cur[b], sep);
      const bool conflict_before =
          FirstConflictTime(before[a], before[b], sep) >= 0;
      const bool conflict_after = FirstConflictTime(cur[a], cur[b], sep) >= 0;
      any_before |= conflict_before;
      any_after |= conflict_after;
      ps.outcome = conflict_after    ? PairOutcome::kUnresolved
                   : conflict_before ? PairOutcome::kResolved
                                     : PairOutcome::kSeparated;
      if (conflict_after && res.message.empty()) {
        res.message = StrCat(
            "drones ", a, " and ", b, " come within ", ps.after.distance_m,
            " m (< ", sep, " m) at t = ", ps.after.time_s, " s, at ",
            Where(ps.after.position_a), " and ", Where(ps.after.position_b));
      }
      res.pairs.push_back(ps);
    }
  }
  if (params.mode == DeconflictionMode::kNone) {
    res.outcome = any_before ? DeconflictionOutcome::kNotAttempted
                             : DeconflictionOutcome::kNoConflict;
  } else if (any_after) {
    res.outcome = DeconflictionOutcome::kUnresolved;
  } else {
    res.outcome = any_before ? DeconflictionOutcome::kResolved
                             : DeconflictionOutcome::kNoConflict;
  }
  res.trajectories = std::move(cur);
  return res;
}

}  // namespace vantage::routing
