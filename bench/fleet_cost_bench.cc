// Obstacle-aware leg costs and deconfliction on a repair-like scene (issue
// 8, "Cost model" and "Deconfliction"):
//
//   fleet_cost_bench [--blocks B ...]
//
// Scene: B x B buildings (20 x 20 m footprints, 12-40 m tall, 25 m
// streets), dilated by the 5 m safety distance as repair's obstacle mesh
// is. Stops: per building a 3 x 3 nadir grid 12 m above the roof and one
// facade view per side at mid-height 10 m off the wall: dense clusters
// joined by transits, with legs between facade views blocked by buildings.
//
// 1. Laziness: candidate lists from ObstacleAwareCost::lower_bound_model(),
//    a nearest-neighbour tour and 2-opt/Or-opt (ImproveTour) over the
//    obstacle-aware cost; reports the legs the search touched vs n(n-1)/2,
//    the detours computed and the time per detour, against filling the
//    whole matrix eagerly (for n <= 500).
// 2. Deconfliction: three drones (two sharing a takeoff site) split the
//    stops, fly them with the flight-time model and detour paths, and are
//    deconflicted by hold, altitude and combined: minimum separation per
//    pair before and after, holds, makespan.

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <random>
#include <string>
#include <vector>

#include "core/routing/deconfliction.h"
#include "core/routing/flight_model.h"
#include "core/routing/obstacle_cost.h"
#include "core/routing/tsp_solver.h"
#include "core/visibility/ray_caster.h"

using namespace vantage;
using namespace vantage::routing;

namespace {

constexpr double kSafety = 5.0;
constexpr double kPi = 3.14159265358979323846;

struct Stop {
  Eigen::Vector3d p;
  double heading = 0, pitch = -kPi / 2;
};

void AddBox(geometry::TriangleMesh* m, const Eigen::Vector3d& lo,
            const Eigen::Vector3d& hi) {
  const int base = static_cast<int>(m->vertices.size());
  for (int k = 0; k < 8; ++k) {
    m->vertices.emplace_back(k & 1 ? hi.x() : lo.x(), k & 2 ? hi.y() : lo.y(),
                             k & 4 ? hi.z() : lo.z());
  }
  const int f[12][3] = {{0, 2, 1}, {1, 2, 3}, {4, 5, 6}, {5, 7, 6},
                        {0, 1, 4}, {1, 5, 4}, {2, 6, 3}, {3, 6, 7},
                        {0, 4, 2}, {2, 4, 6}, {1, 3, 5}, {3, 7, 5}};
  for (const auto& t : f)
    m->triangles.emplace_back(base + t[0], base + t[1], base + t[2]);
}

struct Scene {
  geometry::TriangleMesh inflated;
  std::vector<Stop> stops;
  double width = 0;
};

Scene MakeScene(int blocks) {
  Scene s;
  std::mt19937_64 rng(8);
  std::uniform_real_distribution<double> height(12, 40);
  const double pitch = 45;  // 20 m building + 25 m street
  s.width = blocks * pitch;
  for (int bx = 0; bx < blocks; ++bx) {
    for (int by = 0; by < blocks; ++by) {
      const double x0 = bx * pitch, y0 = by * pitch, h = height(rng);
      AddBox(&s.inflated, {x0 - kSafety, y0 - kSafety, -1},
             {x0 + 20 + kSafety, y0 + 20 + kSafety, h + kSafety});
      for (int i = 0; i < 3; ++i)
        for (int j = 0; j < 3; ++j)
          s.stops.push_back(
              {{x0 + 4 + 6 * i, y0 + 4 + 6 * j, h + 12}, 0, -kPi / 2});
      // Facade views 10 m off each wall, facing it, camera level.
      const double z = h / 2;
      s.stops.push_back({{x0 + 10, y0 - 10, z}, 0, 0});
      s.stops.push_back({{x0 + 30, y0 + 10, z}, 1.5 * kPi, 0});
      s.stops.push_back({{x0 + 10, y0 + 30, z}, kPi, 0});
      s.stops.push_back({{x0 - 10, y0 + 10, z}, 0.5 * kPi, 0});
    }
  }
  return s;
}

double Seconds(std::chrono::steady_clock::time_point t0) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0)
      .count();
}

int Laziness(int blocks) {
  Scene scene = MakeScene(blocks);
  auto rc = visibility::RayCaster::Create(scene.inflated);
  if (!rc.ok()) return 1;
  std::vector<Eigen::Vector3d> pts;
  for (const auto& s : scene.stops) pts.push_back(s.p);
  const int n = static_cast<int>(pts.size());
  const double all = 0.5 * n * (n - 1);
  auto cost = ObstacleAwareCost::Create(pts, **rc, ObstacleCostOptions(),
                                        NeverCancelled());
  if (!cost.ok()) return 1;
  const auto t0 = std::chrono::steady_clock::now();
  const auto nb = NearestNeighbourLists((*cost)->lower_bound_model(), 10);
  auto tour = NearestNeighbourTour((*cost)->lower_bound_model(), 0);
  const double euclid = ClosedTourLength((*cost)->lower_bound_model(), tour);
  const double len = ImproveTour(**cost, nb, &tour);
  const double lazy_s = Seconds(t0);
  const ObstacleCostStats st = (*cost)->stats();
  std::printf(
      "blocks %dx%d  n %4d  legs %8.0f | lazy: queried %6lld (%5.2f %%)  "
      "blocked %5lld  detours %5lld  %.2f ms/detour  total %.3f s  "
      "tour %.0f m (straight-line NN %.0f m)\n",
      blocks, blocks, n, all, static_cast<long long>(st.legs_queried),
      100.0 * static_cast<double>(st.legs_queried) / all,
      static_cast<long long>(st.legs_blocked),
      static_cast<long long>(st.detours),
      st.detours ? 1e3 * st.detour_seconds / static_cast<double>(st.detours)
                 : 0.0,
      lazy_s, len, euclid);
  if (n <= 500) {
    auto eager = ObstacleAwareCost::Create(pts, **rc, ObstacleCostOptions(),
                                           NeverCancelled());
    if (!eager.ok()) return 1;
    const auto t1 = std::chrono::steady_clock::now();
    for (int i = 0; i < n; ++i)
      for (int j = i + 1; j < n; ++j) (*eager)->Cost(i, j);
    const ObstacleCostStats se = (*eager)->stats();
    std::printf(
        "                                     | eager: legs %6lld  blocked "
        "%6lld (%4.1f %%)  detours %6lld  %.2f ms/detour  infeasible %lld  "
        "total %.3f s\n",
        static_cast<long long>(se.legs_queried),
        static_cast<long long>(se.legs_blocked),
        100.0 * static_cast<double>(se.legs_blocked) / all,
        static_cast<long long>(se.detours),
        se.detours ? 1e3 * se.detour_seconds / static_cast<double>(se.detours)
                   : 0.0,
        static_cast<long long>(se.infeasible), Seconds(t1));
  }
  return 0;
}

int Fleet(int blocks) {
  Scene scene = MakeScene(blocks);
  auto rc = visibility::RayCaster::Create(scene.inflated);
  if (!rc.ok()) return 1;
  // Nodes 0..2: homes (drones 0 and 1 share the first site), then stops.
  const std::vector<Eigen::Vector3d> homes = {
      {-30, -30, 0}, {-30, -30, 0}, {scene.width + 10, -30, 0}};
  std::vector<Eigen::Vector3d> pts = homes;
  for (const auto& s : scene.stops) pts.push_back(s.p);
  auto cost = ObstacleAwareCost::Create(pts, **rc, ObstacleCostOptions(),
                                        NeverCancelled());
  if (!cost.ok()) return 1;
  const FlightParams fp;
  // Three vertical strips of the block, one per drone.
  std::vector<std::vector<int>> groups(3);
  for (size_t k = 0; k < scene.stops.size(); ++k) {
    const int g = std::clamp(
        static_cast<int>(3 * scene.stops[k].p.x() / scene.width), 0, 2);
    groups[static_cast<size_t>(g)].push_back(static_cast<int>(k) + 3);
  }
  std::vector<std::vector<TrajectoryPoint>> drones;
  for (int d = 0; d < 3; ++d) {
    // Route: nearest neighbour from home, then 2-opt/Or-opt, on a sub-model.
    std::vector<int> nodes = {d};
    nodes.insert(nodes.end(), groups[static_cast<size_t>(d)].begin(),
                 groups[static_cast<size_t>(d)].end());
    const int m = static_cast<int>(nodes.size());
    std::vector<double> mat(static_cast<size_t>(m) * static_cast<size_t>(m));
    for (int i = 0; i < m; ++i)
      for (int j = 0; j < m; ++j)
        mat[static_cast<size_t>(i * m + j)] = (*cost)->Cost(
            nodes[static_cast<size_t>(i)], nodes[static_cast<size_t>(j)]);
    auto sub = MatrixCost::Create(m, mat);
    if (!sub.ok()) return 1;
    auto tour = NearestNeighbourTour(*sub, 0);
    ImproveTour(*sub, NearestNeighbourLists(*sub, 10), &tour);
    std::rotate(tour.begin(), std::find(tour.begin(), tour.end(), 0),
                tour.end());
    tour.push_back(0);
    std::vector<TrajectoryPoint> flight;
    for (size_t k = 0; k < tour.size(); ++k) {
      const int node = nodes[static_cast<size_t>(tour[k])];
      if (k > 0) {
        const int prev = nodes[static_cast<size_t>(tour[k - 1])];
        const auto path = (*cost)->LegPath(prev, node);
        for (size_t v = 1; v + 1 < path.size(); ++v) {
          TrajectoryPoint tp;
          tp.role = TrajectoryRole::kTransit;
          tp.position = path[v];
          flight.push_back(tp);
        }
      }
      TrajectoryPoint tp;
      tp.position = pts[static_cast<size_t>(node)];
      if (node < 3) {
        tp.role = TrajectoryRole::kHome;
      } else {
        const Stop& s = scene.stops[static_cast<size_t>(node - 3)];
        tp.heading_rad = s.heading;
        tp.gimbal_pitch_rad = s.pitch;
        tp.hold_s = fp.SurveyServiceS();
      }
      flight.push_back(tp);
    }
    drones.push_back(std::move(flight));
  }
  std::printf(
      "\nthree drones over %dx%d blocks (%zu stops; drones 0 and 1 "
      "share a takeoff site), separation 10 m:\n",
      blocks, blocks, scene.stops.size());
  for (const auto mode :
       {DeconflictionMode::kNone, DeconflictionMode::kHold,
        DeconflictionMode::kAltitude, DeconflictionMode::kCombined}) {
    DeconflictionParams dp;
    dp.mode = mode;
    const auto t0 = std::chrono::steady_clock::now();
    auto res = Deconflict(drones, fp, dp, NeverCancelled());
    const double secs = Seconds(t0);
    if (!res.ok()) {
      std::printf("deconflict failed: %s\n", res.status().ToString().c_str());
      return 1;
    }
    double makespan = 0, held = 0;
    for (size_t d = 0; d < res->trajectories.size(); ++d) {
      makespan = std::max(makespan, res->trajectories[d].end_s());
      for (const double h : res->added_hold_s[d]) held += h;
    }
    const char* name = mode == DeconflictionMode::kNone       ? "none"
                       : mode == DeconflictionMode::kHold     ? "hold"
                       : mode == DeconflictionMode::kAltitude ? "altitude"
                                                              : "combined";
    const char* outcome =
        res->outcome == DeconflictionOutcome::kNoConflict   ? "no-conflict"
        : res->outcome == DeconflictionOutcome::kResolved   ? "resolved"
        : res->outcome == DeconflictionOutcome::kUnresolved ? "unresolved"
                                                            : "not-attempted";
    std::printf("  %-8s %-13s holds %2d (%5.1f s)  makespan %.1f s  %.3f s |",
                name, outcome, res->holds_added, held, makespan, secs);
    for (const auto& ps : res->pairs) {
      std::printf("  %d-%d: %.2f -> %.2f m", ps.a, ps.b, ps.before.distance_m,
                  ps.after.distance_m);
    }
    std::printf("\n");
  }
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  std::vector<int> sizes;
  for (int i = 1; i < argc; ++i) {
    if (std::strcmp(argv[i], "--blocks") == 0 && i + 1 < argc)
      sizes.push_back(std::atoi(argv[++i]));
  }
  if (sizes.empty()) sizes = {4, 6, 8, 12};
  for (const int b : sizes)
    if (Laziness(b) != 0) return 1;
  return Fleet(sizes.front());
}
