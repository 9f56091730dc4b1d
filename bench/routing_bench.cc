// Google Benchmark micro-benchmarks of the routing core.

#include <benchmark/benchmark.h>

#include <random>

#include "core/routing/tsp_solver.h"

namespace {

using namespace vantage;

std::vector<Eigen::Vector3d> Points(int n) {
  std::mt19937_64 rng(42);
  std::uniform_real_distribution<double> u(0, 1000);
  std::vector<Eigen::Vector3d> p;
  for (int i = 0; i < n; ++i) p.emplace_back(u(rng), u(rng), u(rng) * 0.05);
  return p;
}

void BM_NeighbourLists(benchmark::State& state) {
  routing::EuclideanCost cost(Points(static_cast<int>(state.range(0))));
  for (auto _ : state)
    benchmark::DoNotOptimize(routing::NearestNeighbourLists(cost, 10));
  state.SetComplexityN(state.range(0));
}
BENCHMARK(BM_NeighbourLists)->Arg(250)->Arg(1000)->Arg(4000)->Complexity();

void BM_ImproveFromNearestNeighbour(benchmark::State& state) {
  routing::EuclideanCost cost(Points(static_cast<int>(state.range(0))));
  const auto nb = routing::NearestNeighbourLists(cost, 10);
  const auto nn = routing::NearestNeighbourTour(cost, 0);
  double ratio = 0;
  for (auto _ : state) {
    auto t = nn;
    const double len = routing::ImproveTour(cost, nb, &t);
    ratio = len / routing::ClosedTourLength(cost, nn);
  }
  state.counters["len_vs_nn"] = ratio;
}
BENCHMARK(BM_ImproveFromNearestNeighbour)
    ->Arg(250)
    ->Arg(1000)
    ->Arg(4000)
    ->Unit(benchmark::kMillisecond);

void BM_SolveTsp1000Rounds(benchmark::State& state) {
  routing::EuclideanCost cost(Points(static_cast<int>(state.range(0))));
  routing::TspOptions o;
  o.max_iterations = 1000;
  o.time_budget_s = 600;
  NullProgressSink sink;
  for (auto _ : state) {
    auto sol = routing::SolveTsp(cost, o, NeverCancelled(), sink);
    benchmark::DoNotOptimize(sol);
    state.counters["len_vs_nn"] = sol->length / sol->initial_length;
  }
}
BENCHMARK(BM_SolveTsp1000Rounds)
    ->Arg(250)
    ->Arg(1000)
    ->Unit(benchmark::kMillisecond);

}  // namespace

BENCHMARK_MAIN();
