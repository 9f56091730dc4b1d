#include "core/mission/fleet_missions.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <memory>
#include <optional>
#include <unordered_map>

#include "core/common/status_macros.h"
#include "core/common/strings.h"
#include "core/routing/tsp_solver.h"

namespace vantage::mission {

namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();
// Nearest neighbours per node whose legs are priced around obstacles before
// the first solve.
constexpr int kCandidateLegs = 10;

// base(i, j) + (extra_i + extra_j) / 2: a per-node cost (the climb from a
// takeoff site to transit altitude and back) folded into the legs as
// fleet.h asks, so a sortie pays it once.
class FoldedCost final : public routing::CostModel {
 public:
  FoldedCost(const routing::CostModel& base, std::vector<double> extra)
      : base_(base), extra_(std::move(extra)) {}
  int size() const override { return base_.size(); }
  double Cost(int i, int j) const override {
    if (i == j) return 0.0;
    return base_.Cost(i, j) + 0.5 * (extra_[static_cast<size_t>(i)] +
                                     extra_[static_cast<size_t>(j)]);
  }

 private:
  const routing::CostModel& base_;
  std::vector<double> extra_;
};

std::string Xyz(const Eigen::Vector3d& p) {
  return StrCat("(", p.x(), ", ", p.y(), ", ", p.z(), ")");
}

double PolylineLength(const std::vector<Eigen::Vector3d>& p) {
  double len = 0;
  for (size_t i = 1; i < p.size(); ++i) len += (p[i] - p[i - 1]).norm();
  return len;
}

FinalizeOptions Finalize(const FleetMissionRequest& r,
                         const MissionHome& home) {
  FinalizeOptions f;
  f.home = home.position;
  f.heights = r.heights;
  f.grid_north = r.grid_north;
  return f;
}

// A dense CostModel's values with some legs replaced by exact ones (set
// symmetrically). Not thread safe for Set; Cost is const.
class OverriddenCost final : public routing::CostModel {
 public:
  explicit OverriddenCost(const routing::CostModel& base) : base_(base) {}
  int size() const override { return base_.size(); }
  double Cost(int i, int j) const override {
    if (i == j) return 0.0;
    const auto it = exact_.find(Key(i, j));
    return it != exact_.end() ? it->second : base_.Cost(i, j);
  }
  bool Exact(int i, int j) const {
    return i == j || exact_.contains(Key(i, j));
  }
  void Set(int i, int j, double c) { exact_[Key(i, j)] = c; }

 private:
  static uint64_t Key(int i, int j) {
    const auto lo = static_cast<uint64_t>(std::min(i, j));
    const auto hi = static_cast<uint64_t>(std::max(i, j));
    return (lo << 32) | hi;
  }
  const routing::CostModel& base_;
  std::unordered_map<uint64_t, double> exact_;
};

}  // namespace

absl::StatusOr<FleetMissions> PlanFleetMissions(
    const FleetMissionRequest& request, const CancelToken& cancel,
    ProgressSink& progress) {
  const routing::RoutingParams& rp = request.routing;
  RETURN_IF_ERROR(params::ValidateParams(rp));
  RETURN_IF_ERROR(routing::ValidateFlightParams(request.flight));
  if (request.stops.empty())
    return absl::InvalidArgumentError("no waypoints to fly");
  for (const auto& s : request.stops) {
    if (!s.position.allFinite())
      return absl::InvalidArgumentError(
          StrCat("waypoint ", s.source_index, " has a non-finite position"));
  }
  const int m = rp.uav_count;

  double transit_z = -kInf;
  for (const auto& s : request.stops)
    transit_z = std::max(transit_z, s.position.z());
  // The climb column above a home must be clear of the inflated scene from
  // above the inflated ground (the home itself is on the ground).
  const auto climb_clear = [&](const Eigen::Vector3d& h) {
    if (request.obstacles == nullptr) return true;
    const Eigen::Vector3d base =
        h + Eigen::Vector3d(0, 0, request.safety_distance_m + 1.0);
    const Eigen::Vector3d top(h.x(), h.y(), transit_z);
    return base.z() >= top.z() || request.obstacles->Clear(base, top);
  };

  // Homes: the takeoff param; else open ground near the first waypoint
  // (the nearest ground position the scene gives whose climb column is
  // clear), else below the first waypoint at z = 0 of the datum.
  std::vector<MissionHome> homes(static_cast<size_t>(m));
  std::optional<MissionHome> found;  // computed once, shared
  for (int k = 0; k < m; ++k) {
    MissionHome& h = homes[static_cast<size_t>(k)];
    if (const Eigen::Vector3d* t = rp.TakeoffOf(k)) {
      h.position = *t;
      h.source = HomeSource::kTakeoffParam;
      continue;
    }
    if (!found) {
      const Eigen::Vector3d& p0 = request.stops.front().position;
      MissionHome f;
      f.position = Eigen::Vector3d(p0.x(), p0.y(), 0.0);
      f.source = HomeSource::kFirstWaypointDatum;
      if (request.ground_near) {
        for (const Eigen::Vector3d& g : request.ground_near(p0.x(), p0.y())) {
          if (!g.allFinite() || !climb_clear(g)) continue;
          f.position = g;
          f.source = HomeSource::kFirstWaypointGround;
          break;
        }
      }
      found = f;
    }
    h = *found;
  }

  // Depots: distinct homes. A drone climbs vertically above its home to the
  // transit altitude (the highest stop) before flying there, and comes back
  // down the same column: the routing node of a depot is the top of that
  // climb, and the climb is folded into its legs.
  std::vector<Eigen::Vector3d> depot_home;
  std::vector<int> vehicle_depot;
  for (int k = 0; k < m; ++k) {
    const Eigen::Vector3d& h = homes[static_cast<size_t>(k)].position;
    int d = -1;
    for (size_t j = 0; j < depot_home.size(); ++j) {
      if ((depot_home[j] - h).norm() < 1e-6) d = static_cast<int>(j);
    }
    if (d < 0) {
      d = static_cast<int>(depot_home.size());
      depot_home.push_back(h);
    }
    vehicle_depot.push_back(d);
  }
  const int depots = static_cast<int>(depot_home.size());
  std::vector<std::string> home_notes;
  if (homes[0].source == HomeSource::kFirstWaypointDatum) {
    home_notes.push_back(
        "no takeoff given and no scene gives the ground height: every drone "
        "takes off below the first waypoint at z = 0 of the vertical datum");
  } else if (homes[0].source == HomeSource::kFirstWaypointGround) {
    const Eigen::Vector3d& p0 = request.stops.front().position;
    home_notes.push_back(
        StrCat("no takeoff given: every drone takes off from open ground ",
               std::lround((homes[0].position - p0).head<2>().norm()),
               " m from the first waypoint, at ", Xyz(homes[0].position),
               " (ground height from the scene)"));
  }
  std::vector<Eigen::Vector3d> depot_top;
  std::vector<double> climb_m;
  for (const auto& h : depot_home) {
    const double top = std::max(transit_z, h.z());
    depot_top.emplace_back(h.x(), h.y(), top);
    climb_m.push_back(top - h.z());
  }
  for (int d = 0; d < depots; ++d) {
    if (!climb_clear(depot_home[static_cast<size_t>(d)])) {
      return absl::FailedPreconditionError(
          StrCat("the climb above takeoff site ",
                 Xyz(depot_home[static_cast<size_t>(d)]), " to ", transit_z,
                 " m is obstructed by the scene (inflated by ",
                 request.safety_distance_m, " m)"));
    }
  }

  // Nodes: depots (tops of the climbs), then the stops.
  std::vector<Eigen::Vector3d> nodes = depot_top;
  std::vector<routing::FlightStop> flight_stops;
  for (int d = 0; d < depots; ++d) {
    routing::FlightStop fs;
    fs.position = depot_top[static_cast<size_t>(d)];
    // Up and down the climb column once per sortie.
    const double climb_s =
        2.0 * routing::StraightLegProfile(depot_home[static_cast<size_t>(d)],
                                          depot_top[static_cast<size_t>(d)],
                                          0.0, request.flight)
                  .duration_s;
    fs.service_s = climb_s;
    flight_stops.push_back(fs);
  }
  for (const auto& s : request.stops) {
    nodes.push_back(s.position);
    routing::FlightStop fs;
    fs.position = s.position;
    fs.heading_rad = s.heading_rad;
    fs.gimbal_pitch_rad =
        s.gimbal_pitch_rad.value_or(request.default_gimbal_pitch_rad);
    fs.service_s = s.photo ? request.flight.SurveyServiceS() : 0.0;
    flight_stops.push_back(fs);
  }

  progress.Report("route", 0.0,
                  StrCat(request.stops.size(), " waypoints, ", m, " drone(s)"));
  // Lazy obstacle-aware legs. The solver works on dense matrices of lower
  // bounds (straight flight times and lengths, a scene query for none of
  // them); the legs a plan flies are then priced exactly (detour length
  // and time, core/routing/obstacle_cost.h) and written over the bounds,
  // and the fleet is solved again while a plan uses a leg whose exact cost
  // exceeds its bound. At the end every leg flown has its exact cost, so
  // range limits hold for what is flown, and only the legs of the plans
  // were ever detoured (a small fraction of the n^2).
  const routing::EuclideanCost straight(nodes);
  ASSIGN_OR_RETURN(
      const routing::FlightTimeCost straight_time,
      routing::FlightTimeCost::Create(flight_stops, request.flight));
  std::vector<double> extra(nodes.size(), 0.0);
  for (int d = 0; d < depots; ++d)
    extra[static_cast<size_t>(d)] = 2.0 * climb_m[static_cast<size_t>(d)];
  const FoldedCost straight_range(straight, extra);
  std::unique_ptr<routing::ObstacleAwareCost> obstacle_cost;
  std::unique_ptr<routing::FlightTimeCost> detour_time;
  if (request.obstacles != nullptr && !request.post_leg_planner) {
    routing::ObstacleCostOptions oo;
    oo.detour = request.detour;
    ASSIGN_OR_RETURN(obstacle_cost, routing::ObstacleAwareCost::Create(
                                        nodes, *request.obstacles, oo, cancel));
    ASSIGN_OR_RETURN(routing::FlightTimeCost t,
                     routing::FlightTimeCost::Create(
                         flight_stops, request.flight, obstacle_cost.get()));
    detour_time = std::make_unique<routing::FlightTimeCost>(std::move(t));
  }
  OverriddenCost time_cost(straight_time);
  OverriddenCost range_cost(straight_range);

  routing::FleetProblem problem;
  problem.cost = &time_cost;
  problem.range_cost = &range_cost;
  problem.depot_count = depots;
  problem.vehicle_depot = vehicle_depot;
  for (int k = 0; k < m; ++k) problem.vehicle_range.push_back(rp.RangeOf(k));
  problem.return_to_depot = rp.return_to_takeoff;
  problem.objective = rp.objective;
  problem.range_mode = rp.range_mode;
  problem.range_penalty = rp.range_penalty;
  problem.max_sorties = rp.max_sorties;
  problem.sortie_overhead = rp.sortie_overhead_s;
  routing::FleetOptions fo;
  fo.solver = rp.solver;
  fo.seed = rp.seed;
  fo.time_budget_s = rp.time_budget_s;
  fo.max_iterations = rp.max_iterations;
  fo.ga = request.ga;

  FleetMissions out;
  out.notes = home_notes;
  const bool layered =
      m > 1 &&
      (request.deconfliction.mode == routing::DeconflictionMode::kAltitude ||
       request.deconfliction.mode == routing::DeconflictionMode::kCombined);
  // Prices leg a-b exactly; true when its exact cost exceeds its bound.
  const auto price = [&](int a, int b) {
    if (time_cost.Exact(a, b)) return false;
    // An infeasible leg gets its penalty (finite, never worth flying), so
    // the next round routes around it.
    const double len = obstacle_cost->Cost(a, b);
    if (obstacle_cost->LegOutcome(a, b) == routing::DetourOutcome::kClear) {
      // Straight and clear: the bound is exact.
      time_cost.Set(a, b, straight_time.Cost(a, b));
      range_cost.Set(a, b, straight_range.Cost(a, b));
      return false;
    }
    const double t = detour_time->Cost(a, b);
    time_cost.Set(a, b, t);
    range_cost.Set(a, b,
                   len + 0.5 * (extra[static_cast<size_t>(a)] +
                                extra[static_cast<size_t>(b)]));
    return t > straight_time.Cost(a, b) + 1e-9;
  };
  std::vector<std::vector<int>> near;
  if (obstacle_cost) {
    // The candidate legs first: every node's nearest neighbours, the legs
    // a good route is made of (one ray each; detours only where blocked).
    near = routing::NearestNeighbourLists(straight, kCandidateLegs);
    for (int a = 0; a < static_cast<int>(near.size()); ++a) {
      if (cancel.IsCancelled()) return absl::CancelledError("cancelled");
      for (const int b : near[static_cast<size_t>(a)]) price(a, b);
    }
  }
  // A flown leg found blocked: the legs between the two ends'
  // neighbourhoods cross the same obstacle, so they are priced with it
  // (the solver would otherwise try them one round at a time).
  const auto price_corridor = [&](int a, int b) {
    std::vector<int> na = near[static_cast<size_t>(a)];
    std::vector<int> nb = near[static_cast<size_t>(b)];
    na.push_back(a);
    nb.push_back(b);
    for (const int x : na) {
      for (const int y : nb) {
        if (x != y) price(x, y);
      }
    }
  };
  const int n_nodes = static_cast<int>(nodes.size());
  constexpr int kMaxRounds = 30;
  constexpr int kFullPricingRound = 6;
  constexpr int kMaxFullPricing = 3000;
  for (int round = 0;; ++round) {
    out.solver_rounds = round + 1;
    ASSIGN_OR_RETURN(out.plan,
                     routing::SolveFleet(problem, fo, cancel, progress));
    if (cancel.IsCancelled()) return absl::CancelledError("cancelled");
    if (!obstacle_cost) break;
    // One pass over the legs the plan flies: price them, and remember one
    // that has no detour (refused if the plan still needs it at the end).
    int raised = 0;
    std::optional<std::pair<int, int>> infeasible;
    for (const auto& v : out.plan.vehicles) {
      for (size_t si = 0; si < v.sorties.size(); ++si) {
        const std::vector<int>& stops = v.sorties[si].stops;
        const bool returns = si + 1 < v.sorties.size() || rp.return_to_takeoff;
        const size_t legs = stops.size() + (returns ? 1 : 0);
        for (size_t i = 0; i < legs; ++i) {
          const int a = i == 0 ? v.depot : stops[i - 1];
          const int b = i < stops.size() ? stops[i] : v.depot;
          if (price(a, b)) {
            ++raised;
            price_corridor(a, b);
          }
          if (!infeasible && obstacle_cost->LegOutcome(a, b) ==
                                 routing::DetourOutcome::kInfeasible)
            infeasible = std::pair{a, b};
        }
      }
    }
    if (raised == 0) {
      if (infeasible) {
        return absl::FailedPreconditionError(
            StrCat("every route needs a leg that cannot be flown around the "
                   "inflated scene (no detour within the search limits), "
                   "e.g. between ",
                   Xyz(nodes[static_cast<size_t>(infeasible->first)]), " and ",
                   Xyz(nodes[static_cast<size_t>(infeasible->second)])));
      }
      break;
    }
    if (round + 1 == kFullPricingRound && n_nodes <= kMaxFullPricing) {
      // Still changing: price every leg once (bounded n), so the next round
      // solves on exact costs and is the last.
      progress.Report("route", 0.5,
                      StrCat("pricing all ", n_nodes, " x ", n_nodes, " legs"));
      for (int a = 0; a < n_nodes; ++a) {
        if (cancel.IsCancelled()) return absl::CancelledError("cancelled");
        for (int b = a + 1; b < n_nodes; ++b) price(a, b);
      }
    }
    if (round + 1 == kMaxRounds) {
      return absl::FailedPreconditionError(
          StrCat("the routes kept changing while legs were priced around the "
                 "obstacle scene (",
                 kMaxRounds,
                 " rounds); raise time_budget_s or "
                 "give a takeoff clear of buildings"));
    }
    // Later rounds start from scratch on the updated matrix; they need less
    // time than the first (most legs keep their bounds).
    fo.time_budget_s = std::max(0.05, rp.time_budget_s / 4);
    progress.Report("route", 0.5,
                    StrCat(raised,
                           " flown leg(s) detoured around the scene: "
                           "routing again (round ",
                           round + 2, ")"));
  }
  if (obstacle_cost) out.obstacle_stats = obstacle_cost->stats();

  progress.Report("mission", 0.0, "building missions");
  std::vector<std::vector<routing::TrajectoryPoint>> sequences;
  for (int k = 0; k < m; ++k) {
    const routing::VehiclePlan& vp = out.plan.vehicles[static_cast<size_t>(k)];
    const int d = vp.depot;
    const MissionHome& home = homes[static_cast<size_t>(k)];
    Mission mission;
    mission.crs = request.crs;
    mission.uav_index = k;
    mission.uav_count = m;
    mission.closed = false;
    mission.home = home;
    mission.cruise_speed_m_s = request.flight.speed_m_s;
    std::vector<bool> explicit_heading;
    const auto add = [&](WaypointRole role, const Eigen::Vector3d& p,
                         int sortie) -> MissionWaypoint& {
      MissionWaypoint w;
      w.role = role;
      w.position = p;
      w.sortie = sortie;
      w.gimbal_pitch_rad = 0.0;
      mission.waypoints.push_back(w);
      explicit_heading.push_back(false);
      return mission.waypoints.back();
    };
    const Eigen::Vector3d& top = depot_top[static_cast<size_t>(d)];
    // With altitude layers the deconfliction flies the climbs (to the
    // drone's own layer); otherwise every drone climbs to transit altitude
    // above its home.
    const bool climbs = !layered && climb_m[static_cast<size_t>(d)] > 1e-6;
    DroneReport report;
    report.uav_index = k;
    report.range_m = rp.RangeOf(k);
    const int sorties = static_cast<int>(vp.sorties.size());
    for (int s = 0; s < sorties; ++s) {
      const routing::Sortie& so = vp.sorties[static_cast<size_t>(s)];
      const size_t first_wp = mission.waypoints.size();
      add(WaypointRole::kTakeoff, home.position, s);
      if (climbs) add(WaypointRole::kTransit, top, s);
      int prev = d;
      const auto fly_to = [&](int node) -> absl::Status {
        const Eigen::Vector3d& a = nodes[static_cast<size_t>(prev)];
        const Eigen::Vector3d& b = nodes[static_cast<size_t>(node)];
        std::vector<Eigen::Vector3d> path;
        if (obstacle_cost) {
          path = obstacle_cost->LegPath(prev, node);
        } else if (request.post_leg_planner) {
          ASSIGN_OR_RETURN(path, request.post_leg_planner(a, b));
        }
        if (path.size() > 2) ++out.colliding_legs;
        for (size_t i = 1; i + 1 < path.size(); ++i)
          add(WaypointRole::kTransit, path[i], s);
        prev = node;
        return absl::OkStatus();
      };
      for (const int node : so.stops) {
        RETURN_IF_ERROR(fly_to(node));
        const FleetStop& st = request.stops[static_cast<size_t>(node - depots)];
        MissionWaypoint& w = add(WaypointRole::kSurvey, st.position, s);
        w.source_index = st.source_index;
        w.gimbal_pitch_rad =
            st.gimbal_pitch_rad.value_or(request.default_gimbal_pitch_rad);
        if (st.photo) w.actions.push_back(ActionType::kTakePhoto);
        if (st.heading_rad) {
          w.heading_rad = *st.heading_rad;
          explicit_heading.back() = true;
        }
      }
      const bool last = s + 1 == sorties;
      if (!last || rp.return_to_takeoff) {
        RETURN_IF_ERROR(fly_to(d));
        if (climbs) add(WaypointRole::kTransit, top, s);
        add(WaypointRole::kReturn, home.position, s);
      }
      std::vector<Eigen::Vector3d> flown;
      for (size_t i = first_wp; i < mission.waypoints.size(); ++i)
        flown.push_back(mission.waypoints[i].position);
      report.sortie_length_m.push_back(PolylineLength(flown));
      report.waypoint_count += static_cast<int>(so.stops.size());
    }
    report.sortie_count = sorties;
    mission.sortie_count = std::max(sorties, 1);
    for (const double l : report.sortie_length_m) report.length_m += l;
    mission.length_m = report.length_m;
    RETURN_IF_ERROR(FinalizeMission(&mission, explicit_heading,
                                    request.to_wgs84, Finalize(request, home)));
    mission.home.source = home.source;

    // Timed sequence: holds for photos and battery swaps.
    std::vector<routing::TrajectoryPoint> points;
    for (const MissionWaypoint& w : mission.waypoints) {
      routing::TrajectoryPoint tp;
      tp.position = w.position;
      switch (w.role) {
        case WaypointRole::kTakeoff:
        case WaypointRole::kReturn:
          tp.role = routing::TrajectoryRole::kHome;
          break;
        case WaypointRole::kSurvey:
          tp.role = routing::TrajectoryRole::kSurvey;
          tp.heading_rad = w.heading_rad;
          tp.gimbal_pitch_rad = w.gimbal_pitch_rad;
          if (!w.actions.empty()) tp.hold_s = request.flight.SurveyServiceS();
          break;
        case WaypointRole::kTransit:
          tp.role = routing::TrajectoryRole::kTransit;
          break;
      }
      if (w.role == WaypointRole::kTakeoff && w.sortie > 0)
        tp.hold_s = rp.sortie_overhead_s;
      points.push_back(tp);
    }
    if (points.empty()) {
      routing::TrajectoryPoint tp;
      tp.role = routing::TrajectoryRole::kHome;
      tp.position = home.position;
      points.push_back(tp);
    }
    sequences.push_back(std::move(points));
    out.missions.push_back(std::move(mission));
    out.drones.push_back(std::move(report));
  }

  // Deconfliction: holds (or altitude layers for the transits) until every
  // pair keeps the separation; the report gives each pair's minimum before
  // and after.
  // A step of the "mission" stage (between building the missions and
  // flying the holds into them), not a stage of its own.
  StepProgress deconflict(progress, "mission", 0.3, 0.8);
  deconflict.Report("deconflict", 0.0, StrCat(m, " trajectories"));
  routing::DeconflictionParams dp = request.deconfliction;
  ASSIGN_OR_RETURN(routing::DeconflictionResult dr,
                   routing::Deconflict(sequences, request.flight, dp, cancel));
  if (layered && request.obstacles != nullptr) {
    // Layers are above every survey point, not above every obstacle: fly
    // them only where they are clear of the inflated scene.
    bool clear = true;
    for (const auto& t : dr.trajectories) {
      for (size_t i = 1; i < t.points.size() && clear; ++i) {
        const Eigen::Vector3d& a = t.points[i - 1].position;
        const Eigen::Vector3d& b = t.points[i].position;
        if (t.points[i - 1].role == routing::TrajectoryRole::kHome ||
            t.points[i].role == routing::TrajectoryRole::kHome)
          continue;  // the climb column, checked above
        clear = request.obstacles->Clear(a, b);
      }
    }
    if (!clear) {
      out.notes.push_back(
          "an altitude-layer transit would cross the obstacle scene: "
          "deconflicted by holding instead");
      dp.mode = routing::DeconflictionMode::kHold;
      ASSIGN_OR_RETURN(
          dr, routing::Deconflict(sequences, request.flight, dp, cancel));
    }
  }
  out.separated = dr.outcome != routing::DeconflictionOutcome::kUnresolved &&
                  dr.outcome != routing::DeconflictionOutcome::kNotAttempted;
  if (!dr.message.empty()) out.notes.push_back(dr.message);
  out.min_separation_m = kInf;
  out.min_separation_before_m = kInf;
  for (const auto& p : dr.pairs) {
    for (const auto& [a, b] : {std::pair{p.a, p.b}, std::pair{p.b, p.a}}) {
      out.drones[static_cast<size_t>(a)].separation.push_back(
          {.other_uav = b,
           .min_distance_m = p.after.distance_m,
           .at_time_s = p.after.time_s,
           .before_deconfliction_m = p.before.distance_m});
    }
    out.min_separation_m = std::min(out.min_separation_m, p.after.distance_m);
    out.min_separation_before_m =
        std::min(out.min_separation_before_m, p.before.distance_m);
  }
  deconflict.Report(
      "deconflict", 1.0,
      m > 1 ? fmt::format("minimum separation {:.1f} m ({:.1f} m before)",
                          out.min_separation_m, out.min_separation_before_m)
            : std::string("one drone"));

  // The missions fly the deconflicted trajectories: their timing, holds and
  // any layer transits the deconfliction inserted.
  for (int k = 0; k < m; ++k) {
    const routing::TimedTrajectory& t = dr.trajectories[static_cast<size_t>(k)];
    Mission& mission = out.missions[static_cast<size_t>(k)];
    std::vector<MissionWaypoint> flown;
    size_t next = 0;
    int sortie = 0;
    for (size_t i = 0; i < t.points.size(); ++i) {
      const routing::TrajectoryPoint& tp = t.points[i];
      MissionWaypoint w;
      if (next < mission.waypoints.size() &&
          (mission.waypoints[next].position - tp.position).norm() < 1e-9) {
        w = mission.waypoints[next++];
        sortie = w.sortie;
      } else if (!mission.waypoints.empty()) {
        w.role = WaypointRole::kTransit;
        w.position = tp.position;
        w.sortie = sortie;
        w.heading_rad = flown.empty() ? 0.0 : flown.back().heading_rad;
        w.true_heading_rad =
            flown.empty() ? 0.0 : flown.back().true_heading_rad;
        w.geodetic.reset();
      } else {
        continue;  // a drone on the ground has no waypoints
      }
      w.eta_s = t.arrival_s[i];
      w.hold_s = tp.hold_s;
      flown.push_back(std::move(w));
      if (i < dr.added_hold_s[static_cast<size_t>(k)].size())
        out.hold_added_s += dr.added_hold_s[static_cast<size_t>(k)][i];
    }
    if (flown.size() != mission.waypoints.size()) {
      // Inserted transits need their WGS84 and heights.
      std::vector<bool> explicit_heading(flown.size(), true);
      mission.waypoints = std::move(flown);
      const HomeSource source = mission.home.source;
      RETURN_IF_ERROR(FinalizeMission(&mission, explicit_heading,
                                      request.to_wgs84,
                                      Finalize(request, mission.home)));
      mission.home.source = source;
      double len = 0;
      for (size_t i = 1; i < mission.waypoints.size(); ++i)
        len +=
            (mission.waypoints[i].position - mission.waypoints[i - 1].position)
                .norm();
      mission.length_m = len;
      out.drones[static_cast<size_t>(k)].length_m = len;
    } else {
      mission.waypoints = std::move(flown);
    }
    mission.flight_time_s = mission.waypoints.empty() ? 0.0 : t.end_s();
    out.drones[static_cast<size_t>(k)].flight_time_s = mission.flight_time_s;
    out.total_length_m += mission.length_m;
    out.makespan_s = std::max(out.makespan_s, mission.flight_time_s);
  }
  progress.Report("mission", 1.0, StrCat(m, " mission(s)"));
  return out;
}

}  // namespace vantage::mission
