// Route solver quality on TSPLIB: tour length (TSPLIB nint rounding) vs the
// published optimum, for our default solver and, as the baseline, its own
// nearest-neighbour construction, measured in the same run.
//
//   tsplib_gap [--budget S] [--seed N] [DIR]
// DIR defaults to ../shared/data/tsplib (optimal.txt + *.tsp).

#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <map>
#include <sstream>
#include <string>

#include "bench/tsplib.h"
#include "core/routing/tsp_solver.h"

using namespace vantage;

int main(int argc, char** argv) {
  std::string dir = std::string(VANTAGE_SHARED_DATA) + "/tsplib";
  double budget = 5.0;
  uint64_t seed = 1;
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    if (a == "--budget" && i + 1 < argc)
      budget = std::atof(argv[++i]);
    else if (a == "--seed" && i + 1 < argc)
      seed = std::strtoull(argv[++i], nullptr, 10);
    else
      dir = a;
  }
  std::ifstream opt(dir + "/optimal.txt");
  if (!opt) {
    std::fprintf(stderr, "no %s/optimal.txt\n", dir.c_str());
    return 1;
  }
  std::printf("TSPLIB gap, solver budget %.1f s per instance, seed %llu\n",
              budget, static_cast<unsigned long long>(seed));
  std::printf("%-10s %6s %9s %9s %8s %9s %8s %9s %7s\n", "instance", "n",
              "optimum", "ours", "gap%", "nn", "nn-gap%", "rounds", "time-s");
  std::string line;
  double sum_gap = 0;
  int count = 0;
  while (std::getline(opt, line)) {
    if (line.empty() || line[0] == '#') continue;
    std::istringstream ss(line);
    std::string name;
    int n = 0;
    long optimum = 0;
    if (!(ss >> name >> n >> optimum)) continue;
    bench::TsplibInstance inst;
    if (!bench::ReadTsplib(dir + "/" + name + ".tsp", &inst)) {
      std::fprintf(stderr, "cannot read %s\n", name.c_str());
      continue;
    }
    routing::EuclideanCost cost(inst.points);
    routing::TspOptions o;
    o.seed = seed;
    o.time_budget_s = budget;
    NullProgressSink sink;
    auto sol = routing::SolveTsp(cost, o, NeverCancelled(), sink);
    if (!sol.ok()) {
      std::fprintf(stderr, "%s: %s\n", name.c_str(),
                   std::string(sol.status().message()).c_str());
      continue;
    }
    const long ours = bench::TsplibLength(inst.points, sol->tour);
    const auto nn_tour = routing::NearestNeighbourTour(cost, 0);
    const long nn = bench::TsplibLength(inst.points, nn_tour);
    const double gap = 100.0 * static_cast<double>(ours - optimum) /
                       static_cast<double>(optimum);
    const double nn_gap = 100.0 * static_cast<double>(nn - optimum) /
                          static_cast<double>(optimum);
    sum_gap += gap;
    ++count;
    std::printf("%-10s %6zu %9ld %9ld %8.2f %9ld %8.2f %9lld %7.2f\n",
                name.c_str(), inst.points.size(), optimum, ours, gap, nn,
                nn_gap, static_cast<long long>(sol->iterations),
                sol->solve_time_s);
    std::fflush(stdout);
  }
  if (count > 0)
    std::printf("mean gap %.2f%% over %d instances\n", sum_gap / count, count);
  return 0;
}
