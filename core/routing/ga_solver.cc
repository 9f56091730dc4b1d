#include "core/routing/ga_solver.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <numeric>
#include <random>

#include "core/common/strings.h"

namespace vantage::routing {

namespace {

struct Individual {
  std::vector<int> tour;
  double length = 0;
};

// OX1: a slice of parent a, the rest in parent b's order.
void OrderedCrossover(const std::vector<int>& a, const std::vector<int>& b,
                      std::mt19937_64& rng, std::vector<char>* used,
                      std::vector<int>* child) {
  const int n = static_cast<int>(a.size());
  std::uniform_int_distribution<int> pos(0, n - 1);
  int i = pos(rng), j = pos(rng);
  if (i > j) std::swap(i, j);
  child->assign(static_cast<size_t>(n), -1);
  used->assign(static_cast<size_t>(n), 0);
  for (int k = i; k <= j; ++k) {
    (*child)[static_cast<size_t>(k)] = a[static_cast<size_t>(k)];
    (*used)[static_cast<size_t>(a[static_cast<size_t>(k)])] = 1;
  }
  int w = (j + 1) % n;
  for (int k = 0; k < n; ++k) {
    const int g = b[static_cast<size_t>((j + 1 + k) % n)];
    if ((*used)[static_cast<size_t>(g)]) continue;
    (*child)[static_cast<size_t>(w)] = g;
    w = (w + 1) % n;
  }
}

// sko crossover_pmx on one pair, in place: for each position of the
// segment [i, j), swap the two values within each parent so that position
// k of a gets b's value and vice versa.
void PmxPair(std::vector<int>* a, std::vector<int>* b, std::mt19937_64& rng,
             std::vector<int>* pos_a, std::vector<int>* pos_b) {
  const int n = static_cast<int>(a->size());
  // sko: two draws in [0, n - 1), ordered, the upper bound exclusive.
  std::uniform_int_distribution<int> pos(0, n - 2);
  int i = pos(rng), j = pos(rng);
  if (i >= j) {
    std::swap(i, j);
    ++j;
  }
  pos_a->resize(static_cast<size_t>(n));
  pos_b->resize(static_cast<size_t>(n));
  for (int k = 0; k < n; ++k) {
    (*pos_a)[static_cast<size_t>((*a)[static_cast<size_t>(k)])] = k;
    (*pos_b)[static_cast<size_t>((*b)[static_cast<size_t>(k)])] = k;
  }
  for (int k = i; k < j; ++k) {
    const int v1 = (*a)[static_cast<size_t>(k)];
    const int v2 = (*b)[static_cast<size_t>(k)];
    const int p1 = (*pos_a)[static_cast<size_t>(v2)];
    const int p2 = (*pos_b)[static_cast<size_t>(v1)];
    std::swap((*a)[static_cast<size_t>(k)], (*a)[static_cast<size_t>(p1)]);
    std::swap((*b)[static_cast<size_t>(k)], (*b)[static_cast<size_t>(p2)]);
    (*pos_a)[static_cast<size_t>(v1)] = p1;
    (*pos_a)[static_cast<size_t>(v2)] = k;
    (*pos_b)[static_cast<size_t>(v1)] = k;
    (*pos_b)[static_cast<size_t>(v2)] = p2;
  }
}

// sko reverse(): a segment [i, j) drawn as in PmxPair, reversed.
void ReverseSegment(std::vector<int>* t, std::mt19937_64& rng) {
  const int n = static_cast<int>(t->size());
  std::uniform_int_distribution<int> pos(0, n - 2);
  int i = pos(rng), j = pos(rng);
  if (i >= j) {
    std::swap(i, j);
    ++j;
  }
  std::reverse(t->begin() + i, t->begin() + j);
}

}  // namespace

absl::StatusOr<TspSolution> SolveTspGa(const CostModel& cost,
                                       const GaOptions& o,
                                       const CancelToken& cancel,
                                       ProgressSink& progress) {
  using Clock = std::chrono::steady_clock;
  const auto t0 = Clock::now();
  const int n = cost.size();
  if (n < 1) return absl::InvalidArgumentError("TSP needs at least one stop");
  if (o.population < 4 || o.elites < 0 || o.elites >= o.population ||
      o.tournament < 1 || o.max_generations < 1 || !(o.time_budget_s > 0) ||
      o.mutation_rate < 0 || o.mutation_rate > 1) {
    return absl::InvalidArgumentError("bad GA options");
  }
  if (absl::Status s = params::ValidateParams(o); !s.ok()) return s;
  const auto elapsed = [&] {
    return std::chrono::duration<double>(Clock::now() - t0).count();
  };
  if (n <= 3) {
    TspSolution sol = TrivialTsp(cost);
    sol.solve_time_s = elapsed();
    progress.Report("ga", 1.0, "trivial instance");
    return sol;
  }
  TspSolution sol;
  std::mt19937_64 rng(o.seed);
  std::vector<Individual> pop(static_cast<size_t>(o.population));
  for (auto& ind : pop) {
    ind.tour.resize(static_cast<size_t>(n));
    std::iota(ind.tour.begin(), ind.tour.end(), 0);
    std::shuffle(ind.tour.begin(), ind.tour.end(), rng);
    ind.length = ClosedTourLength(cost, ind.tour);
  }
  const auto by_length = [](const Individual& a, const Individual& b) {
    return a.length < b.length;
  };
  std::sort(pop.begin(), pop.end(), by_length);
  sol.initial_length = pop[0].length;
  std::uniform_int_distribution<int> pick(0, o.population - 1);
  std::uniform_int_distribution<int> pos(0, n - 1);
  std::uniform_real_distribution<double> u(0, 1);
  std::vector<Individual> next(pop.size());
  std::vector<char> used;
  std::vector<int> pos_a, pos_b;
  std::vector<Individual> both;
  sol.outcome = TspOutcome::kIterationLimit;
  int64_t gen = 0;
  double last_report = 0;
  const auto select = [&]() -> const Individual& {
    int best = pick(rng);
    for (int k = 1; k < o.tournament; ++k) {
      const int c = pick(rng);
      if (pop[static_cast<size_t>(c)].length <
          pop[static_cast<size_t>(best)].length)
        best = c;
    }
    return pop[static_cast<size_t>(best)];
  };
  for (; gen < o.max_generations; ++gen) {
    if (cancel.IsCancelled()) return absl::CancelledError("cancelled");
    const double t = elapsed();
    if (t >= o.time_budget_s) {
      sol.outcome = TspOutcome::kTimeBudget;
      break;
    }
    if (t - last_report >= 0.1) {
      last_report = t;
      progress.Report(
          "ga",
          std::min(1.0, std::max(static_cast<double>(gen) /
                                     static_cast<double>(o.max_generations),
                                 t / o.time_budget_s)),
          fmt::format("length {:.1f} at generation {}", pop[0].length, gen));
    }
    if (o.variant == GaOptions::Variant::kScikitOpt) {
      // sko GA_TSP.run: selection, crossover of pairs (0,1), (2,3), ...,
      // mutation, then the best `population` of parents + offspring live.
      for (auto& child : next) child = select();
      for (size_t c = 0; c + 1 < next.size(); c += 2)
        PmxPair(&next[c].tour, &next[c + 1].tour, rng, &pos_a, &pos_b);
      for (auto& child : next) {
        if (u(rng) < o.mutation_rate) ReverseSegment(&child.tour, rng);
        child.length = ClosedTourLength(cost, child.tour);
      }
      both.assign(pop.begin(), pop.end());
      both.insert(both.end(), next.begin(), next.end());
      std::stable_sort(both.begin(), both.end(), by_length);
      std::copy(both.begin(), both.begin() + o.population, pop.begin());
      continue;
    }
    for (int e = 0; e < o.elites; ++e)
      next[static_cast<size_t>(e)] = pop[static_cast<size_t>(e)];
    for (size_t c = static_cast<size_t>(o.elites); c < next.size(); ++c) {
      OrderedCrossover(select().tour, select().tour, rng, &used, &next[c].tour);
      if (u(rng) < o.mutation_rate) {
        int i = pos(rng), j = pos(rng);
        if (i > j) std::swap(i, j);
        std::reverse(next[c].tour.begin() + i, next[c].tour.begin() + j + 1);
      }
      next[c].length = ClosedTourLength(cost, next[c].tour);
    }
    pop.swap(next);
    std::sort(pop.begin(), pop.end(), by_length);
  }
  sol.iterations = gen;
  sol.tour = pop[0].tour;
  std::rotate(sol.tour.begin(), std::find(sol.tour.begin(), sol.tour.end(), 0),
              sol.tour.end());
  sol.length = ClosedTourLength(cost, sol.tour);
  sol.solve_time_s = elapsed();
  progress.Report(
      "ga", 1.0,
      fmt::format("length {:.1f} after {} generations", sol.length, gen));
  return sol;
}

}  // namespace vantage::routing
