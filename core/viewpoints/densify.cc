#include "core/viewpoints/densify.h"

#include <algorithm>

namespace vantage::viewpoints {

absl::StatusOr<DensifiedNetwork> Densify(const NetworkAtOverlap& network_at,
                                         const DensifyParams& p,
                                         const CancelToken& cancel) {
  if (absl::Status s = p.Validate(); !s.ok()) return s;
  auto first = network_at(p.start_overlap);
  if (!first.ok()) return first.status();
  DensifiedNetwork best{std::move(first->first), std::move(first->second), {}};
  const auto record = [&](double o, const ClusterNetwork& n,
                          const visibility::VisibilityReport& v,
                          DensifyVerdict verdict) {
    best.steps.push_back({o, static_cast<int>(n.viewpoints.size()),
                          v.seen_enough, v.eligible, v.rate, verdict});
  };
  record(p.start_overlap, best.network, best.visibility,
         DensifyVerdict::kAccepted);
  int misses = 0;
  // Sec. 3: the viewpoint count is compared with the previous iteration's
  // ("increases by 50 % or more ... compared to the previous one"), and a
  // refusal ends densification with the kept set ("the previous viewpoint
  // set will be used in the final viewpoints"). The rate gain is measured
  // against the kept network, so the look-ahead step checks whether the
  // rate "increased further" past a step that gained too little.
  size_t previous = best.network.viewpoints.size();
  for (int k = 1;; ++k) {
    const double o = p.start_overlap + k * p.overlap_step;
    if (o > p.max_overlap + 1e-9) break;
    if (cancel.IsCancelled()) return absl::CancelledError("cancelled");
    auto cand = network_at(o);
    if (!cand.ok()) return cand.status();
    const double growth =
        static_cast<double>(cand->first.viewpoints.size()) /
            static_cast<double>(std::max<size_t>(1, previous)) -
        1.0;
    previous = cand->first.viewpoints.size();
    // Sec. 3: the gain is in the rate (seen / eligible), so the rule means
    // the same on a cluster of 100 samples as on one of 10,000.
    const double gain = cand->second.rate - best.visibility.rate;
    if (growth >= p.max_growth) {
      record(o, cand->first, cand->second, DensifyVerdict::kTooManyViewpoints);
      break;
    }
    if (gain >= p.min_gain_rate - 1e-12) {
      record(o, cand->first, cand->second, DensifyVerdict::kAccepted);
      best.network = std::move(cand->first);
      best.visibility = std::move(cand->second);
      misses = 0;
    } else {
      record(o, cand->first, cand->second, DensifyVerdict::kSmallGain);
      ++misses;
    }
    if (misses > p.look_ahead) break;
  }
  return best;
}

}  // namespace vantage::viewpoints
