#include "core/routing/cost_model.h"

#include <cmath>

#include "core/common/strings.h"

namespace vantage::routing {

absl::StatusOr<MatrixCost> MatrixCost::Create(int n,
                                              std::vector<double> costs) {
  if (n < 0 ||
      costs.size() != static_cast<size_t>(n) * static_cast<size_t>(n)) {
    return absl::InvalidArgumentError(StrCat("cost matrix needs ", n, "x", n,
                                             " entries, got ", costs.size()));
  }
  const auto at = [&](int i, int j) {
    return costs[static_cast<size_t>(i) * static_cast<size_t>(n) +
                 static_cast<size_t>(j)];
  };
  for (int i = 0; i < n; ++i) {
    if (at(i, i) != 0.0) {
      return absl::InvalidArgumentError(
          StrCat("cost(", i, ",", i, ") must be 0"));
    }
    for (int j = i + 1; j < n; ++j) {
      const double a = at(i, j);
      const double b = at(j, i);
      if (!std::isfinite(a) || !std::isfinite(b) || a < 0 || b < 0) {
        return absl::InvalidArgumentError(
            StrCat("cost(", i, ",", j, ") must be finite and non-negative"));
      }
      if (std::abs(a - b) > 1e-9 * std::max(1.0, std::max(a, b))) {
        return absl::InvalidArgumentError(
            StrCat("cost matrix is not symmetric at (", i, ",", j, ")"));
      }
    }
  }
  return MatrixCost(n, std::move(costs));
}

double ClosedTourLength(const CostModel& cost, std::span<const int> tour) {
  if (tour.size() < 2) return 0.0;
  double sum = PathLength(cost, tour);
  sum += cost.Cost(tour.back(), tour.front());
  return sum;
}

double PathLength(const CostModel& cost, std::span<const int> path) {
  double sum = 0.0;
  for (size_t i = 1; i < path.size(); ++i) {
    sum += cost.Cost(path[i - 1], path[i]);
  }
  return sum;
}

absl::Status ValidatePermutation(int n, std::span<const int> tour) {
  if (tour.size() != static_cast<size_t>(n)) {
    return absl::InvalidArgumentError(
        StrCat("tour has ", tour.size(), " stops, expected ", n));
  }
  std::vector<bool> seen(static_cast<size_t>(n), false);
  for (const int v : tour) {
    if (v < 0 || v >= n) {
      return absl::InvalidArgumentError(StrCat("stop ", v, " out of range"));
    }
    if (seen[static_cast<size_t>(v)]) {
      return absl::InvalidArgumentError(StrCat("stop ", v, " visited twice"));
    }
    seen[static_cast<size_t>(v)] = true;
  }
  return absl::OkStatus();
}

}  // namespace vantage::routing
