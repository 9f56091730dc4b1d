// Fleet solver quality on the mTSP benchmarks of ../shared/data/mtsp/README.md:
// min-max on the mTSPLib instances (eil51, berlin52, eil76, rat99; m = 2, 3,
// 5, 7) and on He & Hao's Set I (mtsp51, mtsp100, rat783; m = 3, 5, 10), and
// min-sum with mTSPLib's route-size bounds. Depot = node 1, Euclidean
// distances not rounded. Prints a markdown table with the gap to the best
// known value.
//
//   mtsp_bench [--budget S] [--seed N] [--iterations N] [--solver default|ga]
//              [--instances LIST]
// LIST: comma-separated filters, each a group (minmax, setI, minsum) or an
// instance name (eil51), or group:name (minsum:rat99); default all.

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <sstream>
#include <string>
#include <vector>

#include "bench/tsplib.h"
#include "core/routing/fleet.h"

using namespace vantage;

namespace {

struct Case {
  std::string group;  // minmax | setI | minsum
  std::string name;
  std::string file;  // under VANTAGE_SHARED_DATA
  int m;
  double best;
  int lo = 0, hi = 0;  // route-size bounds (minsum)
};

std::vector<Case> Cases() {
  const std::string t = "/tsplib/", s = "/mtsp/";
  std::vector<Case> c;
  auto mm = [&](const std::string& name, std::vector<double> best) {
    const int ms[] = {2, 3, 5, 7};
    for (int i = 0; i < 4; ++i)
      c.push_back({"minmax", name, t + name + ".tsp", ms[i], best[i]});
  };
  mm("eil51", {222.73, 159.57, 118.13, 112.07});
  mm("berlin52", {4110.21, 3069.59, 2440.92, 2440.92});
  mm("eil76", {280.85, 195.72, 142.88, 127.56});
  mm("rat99", {679.02, 517.72, 454.23, 437.17});
  auto set1 = [&](const std::string& name, const std::string& file,
                  std::vector<double> best) {
    const int ms[] = {3, 5, 10};
    for (int i = 0; i < 3; ++i)
      c.push_back({"setI", name, file, ms[i], best[i]});
  };
  set1("mtsp51", s + "mtsp51.tsp", {159.57, 118.13, 112.07});
  set1("mtsp100", s + "mtsp100.tsp", {8509.17, 6765.73, 6358.49});
  set1("rat783", t + "rat783.tsp", {3064.01, 1968.76, 1317.36});
  auto ms = [&](const std::string& name, int m, double best, int lo, int hi) {
    c.push_back({"minsum", name, t + name + ".tsp", m, best, lo, hi});
  };
  ms("eil51", 2, 442.32, 23, 27);
  ms("eil51", 3, 464.11, 15, 20);
  ms("eil51", 5, 529.70, 7, 12);
  ms("eil51", 7, 601.99, 5, 10);
  ms("berlin52", 2, 7753.89, 10, 41);
  ms("berlin52", 3, 8106.85, 10, 27);
  ms("berlin52", 5, 9100.08, 6, 17);
  ms("berlin52", 7, 9793.77, 4, 17);
  ms("eil76", 2, 558.59, 36, 39);
  ms("eil76", 3, 579.30, 21, 30);
  ms("eil76", 5, 671.45, 12, 17);
  ms("eil76", 7, 747.62, 7, 15);
  ms("rat99", 2, 1330.70, 46, 52);
  ms("rat99", 3, 1502.20, 27, 36);
  ms("rat99", 5, 1803.61, 13, 30);
  ms("rat99", 7, 2170.22, 9, 22);
  return c;
}

bool Selected(const Case& c, const std::string& list) {
  if (list.empty()) return true;
  std::stringstream ss(list);
  std::string f;
  while (std::getline(ss, f, ',')) {
    if (f == c.group || f == c.name || f == c.group + ":" + c.name ||
        f == c.group + ":" + c.name + ":" + std::to_string(c.m))
      return true;
  }
  return false;
}

}  // namespace

int main(int argc, char** argv) {
  double budget = 30.0;
  uint64_t seed = 1;
  int64_t iterations = 0;
  std::string list, solver = "default";
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    if (a == "--budget" && i + 1 < argc)
      budget = std::atof(argv[++i]);
    else if (a == "--seed" && i + 1 < argc)
      seed = std::strtoull(argv[++i], nullptr, 10);
    else if (a == "--iterations" && i + 1 < argc)
      iterations = std::strtoll(argv[++i], nullptr, 10);
    else if (a == "--instances" && i + 1 < argc)
      list = argv[++i];
    else if (a == "--solver" && i + 1 < argc)
      solver = argv[++i];
    else {
      std::fprintf(stderr, "unknown argument %s\n", a.c_str());
      return 2;
    }
  }
  std::printf("mTSP gap, solver %s, budget %.1f s per instance, seed %llu\n\n",
              solver.c_str(), budget, static_cast<unsigned long long>(seed));
  std::printf(
      "| group | instance | m | bounds | best known | ours | gap %% | "
      "initial | iterations | time s | stops per drone |\n"
      "|---|---|---|---|---|---|---|---|---|---|---|\n");
  std::string group;
  double sum = 0, group_sum = 0;
  int count = 0, group_count = 0;
  auto flush_group = [&] {
    if (group_count > 0)
      std::printf("| %s | **mean** | | | | | **%.2f** | | | | |\n",
                  group.c_str(), group_sum / group_count);
    group_sum = 0;
    group_count = 0;
  };
  for (const Case& c : Cases()) {
    if (!Selected(c, list)) continue;
    if (c.group != group) {
      flush_group();
      group = c.group;
    }
    bench::TsplibInstance inst;
    if (!bench::ReadTsplib(std::string(VANTAGE_SHARED_DATA) + c.file, &inst)) {
      std::fprintf(stderr, "cannot read %s\n", c.file.c_str());
      continue;
    }
    routing::EuclideanCost cost(inst.points);
    routing::FleetProblem p;
    p.cost = &cost;
    p.depot_count = 1;
    p.vehicle_depot.assign(static_cast<size_t>(c.m), 0);
    p.objective = c.group == "minsum" ? routing::FleetObjective::kMinSum
                                      : routing::FleetObjective::kMinMax;
    if (c.group == "minsum") {
      p.min_stops_per_vehicle = c.lo;
      p.max_stops_per_vehicle = c.hi;
    }
    routing::FleetOptions o;
    o.seed = seed;
    o.time_budget_s = budget;
    o.max_iterations = iterations;
    o.solver = solver == "ga" ? routing::FleetSolver::kGa
                              : routing::FleetSolver::kDefault;
    NullProgressSink sink;
    auto plan = routing::SolveFleet(p, o, NeverCancelled(), sink);
    if (!plan.ok()) {
      std::fprintf(stderr, "%s m=%d: %s\n", c.name.c_str(), c.m,
                   std::string(plan.status().message()).c_str());
      continue;
    }
    // Independent check: every stop exactly once, lengths recomputed from the
    // coordinates.
    std::vector<int> seen(inst.points.size(), 0);
    double worst = 0, total = 0;
    bool valid = plan->vehicles.size() == static_cast<size_t>(c.m);
    std::string sizes;
    for (const auto& v : plan->vehicles) {
      double len = 0;
      int stops = 0;
      for (const auto& s : v.sorties) {
        int prev = 0;
        for (int u : s.stops) {
          len += (inst.points[prev] - inst.points[u]).norm();
          ++seen[u];
          ++stops;
          prev = u;
        }
        len += (inst.points[prev] - inst.points[0]).norm();
      }
      if (c.group == "minsum" && (stops < c.lo || stops > c.hi)) valid = false;
      sizes += (sizes.empty() ? "" : "/") + std::to_string(stops);
      worst = std::max(worst, len);
      total += len;
    }
    for (size_t u = 1; u < seen.size(); ++u) valid = valid && seen[u] == 1;
    const double checked = c.group == "minsum" ? total : worst;
    if (!valid || std::abs(checked - plan->objective) > 1e-6 * checked) {
      std::fprintf(stderr,
                   "%s m=%d: INVALID plan (objective %.4f, checked %.4f)\n",
                   c.name.c_str(), c.m, plan->objective, checked);
      return 1;
    }
    const double gap = 100.0 * (plan->objective - c.best) / c.best;
    sum += gap;
    ++count;
    group_sum += gap;
    ++group_count;
    const std::string bounds =
        c.group == "minsum" ? std::to_string(c.lo) + "-" + std::to_string(c.hi)
                            : std::string("-");
    std::printf(
        "| %s | %s | %d | %s | %.2f | %.2f | %.2f | %.2f | %lld | "
        "%.1f | %s |\n",
        c.group.c_str(), c.name.c_str(), c.m, bounds.c_str(), c.best,
        plan->objective, gap, plan->initial_objective,
        static_cast<long long>(plan->iterations), plan->solve_time_s,
        sizes.c_str());
    std::fflush(stdout);
  }
  flush_group();
  if (count > 0)
    std::printf("\nmean gap %.2f%% over %d cases\n", sum / count, count);
  return 0;
}
