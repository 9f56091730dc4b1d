#pragma once

// Viewpoint densification by the visibility test, paper 000 section 2.3 and
// the rules of its section 3: start at 70 % overlap, raise it in 5 % steps
// up to 90 %, keep a denser network only when it makes at least 3 more
// surface points visible from >= 3 viewpoints, try one step further after a
// step that did not (look-ahead), and refuse a step that grows the
// viewpoint count by 50 % or more.

#include <functional>
#include <utility>
#include <vector>

#include "absl/status/statusor.h"
#include "core/common/cancel.h"
#include "core/viewpoints/nadir_network.h"
#include "core/visibility/visibility_rate.h"

namespace vantage::viewpoints {

struct DensifyParams {
  double start_overlap = 0.70;
  double max_overlap = 0.90;
  double overlap_step = 0.05;
  int min_gain_points = 3;
  int look_ahead = 1;
  double max_growth = 0.5;
};

enum class DensifyVerdict { kAccepted, kSmallGain, kTooManyViewpoints };

struct DensifyStep {
  double overlap = 0;
  int viewpoints = 0;
  int seen_enough = 0;
  int eligible = 0;
  double rate = 0;
  DensifyVerdict verdict = DensifyVerdict::kAccepted;
};

struct DensifiedNetwork {
  ClusterNetwork network;
  visibility::VisibilityReport visibility;
  std::vector<DensifyStep> steps;
};

// Builds the network at `overlap` (with inclined-roof retention) and its
// visibility report.
using NetworkAtOverlap =
    std::function<absl::StatusOr<std::pair<ClusterNetwork, visibility::VisibilityReport>>(double overlap)>;

absl::StatusOr<DensifiedNetwork> Densify(const NetworkAtOverlap& network_at, const DensifyParams& params,
                                         const CancelToken& cancel);

}  // namespace vantage::viewpoints
