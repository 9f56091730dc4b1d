// Route solver quality on TSPLIB: tour length (TSPLIB nint rounding, which
// is also the metric the solvers optimise here) vs the published optimum,
// for our default solver and the GA (paper 000 sec. 2.4) and ant colony
// (paper 003 sec. 3.3) baselines at the same budget, measured in the same
// run; plus the time-to-quality curve of one instance.
//
//   tsplib_gap [--budget S] [--seed N] [--instances a,b,...]
//              [--max-n N] [--solvers ours,ga,aco] [--curve NAME]
//              [--curve-times 1,2,5,10] [--markdown] [DIR]
// DIR defaults to ../shared/data/tsplib (optimal.txt + *.tsp). --budget
// applies to every instance; instances above 1002 stops get 3x the budget
// (the acceptance's 10 s / 30 s split) unless --flat-budget. --curve runs
// NAME with each budget of --curve-times (same seed) and prints the gap per
// budget (empty: no curve; default pr1002 when that instance is selected).

#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <map>
#include <set>
#include <sstream>
#include <string>
#include <vector>

#include "bench/tsplib.h"
#include "core/routing/aco_solver.h"
#include "core/routing/ga_solver.h"
#include "core/routing/tsp_solver.h"

using namespace vantage;

namespace {

std::vector<std::string> Split(const std::string& s) {
  std::vector<std::string> out;
  std::stringstream ss(s);
  std::string item;
  while (std::getline(ss, item, ','))
    if (!item.empty()) out.push_back(item);
  return out;
}

struct Run {
  long length = 0;
  double time_s = 0;
  long long rounds = 0;
  bool ok = false;
};

Run Solve(const std::string& solver, const bench::TsplibInstance& inst,
          double budget, uint64_t seed) {
  bench::TsplibCost cost(inst.points);
  NullProgressSink sink;
  absl::StatusOr<routing::TspSolution> sol;
  routing::TspOptions o;
  o.seed = seed;
  o.time_budget_s = budget;
  o.coordinates = &inst.points;
  if (solver == "ours") {
    sol = routing::SolveTsp(cost, o, NeverCancelled(), sink);
  } else if (solver == "ga") {
    routing::GaOptions g;
    g.seed = seed;
    g.time_budget_s = budget;
    g.max_generations = 1'000'000'000;  // the budget ends it
    sol = routing::SolveTspGa(cost, g, NeverCancelled(), sink);
  } else if (solver == "aco") {
    sol = routing::SolveTspAco(cost, routing::AcoOptions{}, o, NeverCancelled(),
                               sink);
  } else {
    std::fprintf(stderr, "unknown solver %s\n", solver.c_str());
    return {};
  }
  if (!sol.ok()) {
    std::fprintf(stderr, "%s/%s: %s\n", inst.name.c_str(), solver.c_str(),
                 std::string(sol.status().message()).c_str());
    return {};
  }
  return {bench::TsplibLength(inst.points, sol->tour), sol->solve_time_s,
          static_cast<long long>(sol->iterations), true};
}

double Gap(long len, long optimum) {
  return 100.0 * static_cast<double>(len - optimum) /
         static_cast<double>(optimum);
}

}  // namespace

int main(int argc, char** argv) {
  std::string dir = std::string(VANTAGE_SHARED_DATA) + "/tsplib";
  double budget = 10.0;
  uint64_t seed = 1;
  bool flat_budget = false;
  int max_n = 1 << 30;
  std::set<std::string> only;
  std::vector<std::string> solvers = {"ours", "ga", "aco"};
  std::string curve = "pr1002";
  std::vector<double> curve_times = {1, 2, 5, 10};
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    const bool has = i + 1 < argc;
    if (a == "--budget" && has) {
      budget = std::atof(argv[++i]);
    } else if (a == "--seed" && has) {
      seed = std::strtoull(argv[++i], nullptr, 10);
    } else if (a == "--instances" && has) {
      for (const auto& s : Split(argv[++i])) only.insert(s);
    } else if (a == "--max-n" && has) {
      max_n = std::atoi(argv[++i]);
    } else if (a == "--solvers" && has) {
      solvers = Split(argv[++i]);
    } else if (a == "--curve" && has) {
      curve = argv[++i];
    } else if (a == "--no-curve") {
      curve.clear();
    } else if (a == "--curve-times" && has) {
      curve_times.clear();
      for (const auto& s : Split(argv[++i]))
        curve_times.push_back(std::atof(s.c_str()));
    } else if (a == "--flat-budget") {
      flat_budget = true;
    } else if (a.rfind("--", 0) == 0) {
      std::fprintf(stderr, "unknown flag %s\n", a.c_str());
      return 2;
    } else {
      dir = a;
    }
  }
  std::ifstream opt(dir + "/optimal.txt");
  if (!opt) {
    std::fprintf(stderr, "no %s/optimal.txt\n", dir.c_str());
    return 1;
  }
  std::printf(
      "TSPLIB gap (nint metric), budget %.1f s per instance%s, seed %llu, "
      "one thread\n\n",
      budget, flat_budget ? "" : " (x3 above 1002 stops)",
      static_cast<unsigned long long>(seed));
  std::printf("| instance | n | optimum |");
  for (const auto& s : solvers)
    std::printf(" %s | %s gap %% | %s s |", s.c_str(), s.c_str(), s.c_str());
  std::printf(" ours rounds |\n|---|---:|---:|");
  for (size_t k = 0; k < solvers.size(); ++k) std::printf("---:|---:|---:|");
  std::printf("---:|\n");
  std::fflush(stdout);
  std::string line;
  std::map<std::string, double> sum_gap;
  std::map<std::string, double> max_gap;
  int count = 0;
  std::map<std::string, std::pair<bench::TsplibInstance, long>> loaded;
  while (std::getline(opt, line)) {
    if (line.empty() || line[0] == '#') continue;
    std::istringstream ss(line);
    std::string name;
    int n = 0;
    long optimum = 0;
    if (!(ss >> name >> n >> optimum)) continue;
    if (n > max_n || (!only.empty() && !only.count(name))) continue;
    bench::TsplibInstance inst;
    if (!bench::ReadTsplib(dir + "/" + name + ".tsp", &inst)) {
      std::fprintf(stderr, "cannot read %s\n", name.c_str());
      continue;
    }
    const double b = (!flat_budget && n > 1002) ? 3 * budget : budget;
    std::printf("| %s | %zu | %ld |", name.c_str(), inst.points.size(),
                optimum);
    long long rounds = 0;
    for (const auto& s : solvers) {
      const Run r = Solve(s, inst, b, seed);
      if (!r.ok) {
        std::printf(" - | - | - |");
        continue;
      }
      const double gap = Gap(r.length, optimum);
      sum_gap[s] += gap;
      max_gap[s] = std::max(max_gap[s], gap);
      if (s == "ours") rounds = r.rounds;
      std::printf(" %ld | %.2f | %.2f |", r.length, gap, r.time_s);
      std::fflush(stdout);
    }
    std::printf(" %lld |\n", rounds);
    std::fflush(stdout);
    ++count;
    loaded.emplace(name, std::make_pair(std::move(inst), optimum));
  }
  if (count > 0) {
    std::printf("\n");
    for (const auto& s : solvers) {
      std::printf("%s: mean gap %.3f%%, max %.2f%% over %d instances\n",
                  s.c_str(), sum_gap[s] / count, max_gap[s], count);
    }
  }
  const auto it = loaded.find(curve);
  if (!curve.empty() && it != loaded.end()) {
    std::printf("\ntime to quality, %s (ours, seed %llu): budget s -> gap %%\n",
                curve.c_str(), static_cast<unsigned long long>(seed));
    std::printf(
        "| budget s | length | gap %% | rounds |\n|---:|---:|---:|---:|\n");
    for (const double t : curve_times) {
      const Run r = Solve("ours", it->second.first, t, seed);
      if (!r.ok) continue;
      std::printf("| %.0f | %ld | %.3f | %lld |\n", t, r.length,
                  Gap(r.length, it->second.second), r.rounds);
      std::fflush(stdout);
    }
  }
  return 0;
}
