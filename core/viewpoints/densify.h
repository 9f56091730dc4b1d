#pragma once

// Viewpoint densification by the visibility test, paper 000 section 2.3 and
// the rules of its section 3: start at 70 % overlap, raise it in 5 % steps
// up to 90 %, keep a denser network only when its visibility rate (eq. 2)
// is at least 3 percentage points higher than the kept one's, try one step
// further after a step that did not (look-ahead), and stop, keeping the
// kept network, at a step that has 50 % or more viewpoints than the
// previous step. The flying height stays fixed
// (nadir_network.h ChooseClusterHeight): a denser network has a shorter
// baseline and more viewpoints, never a higher camera.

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
  // Percentage points of the visibility rate, as a fraction (sec. 3: 3 %).
  double min_gain_rate = 0.03;
  int look_ahead = 1;
  double max_growth = 0.5;

  template <typename V>
  void VisitParams(V& v) {
    v.Double("start_overlap", start_overlap,
             {.min = 0.5,
              .max = 0.9,
              .help = "end-lap = side-lap of the first network"});
    v.Double("max_overlap", max_overlap,
             {.min = 0.5, .max = 0.94, .help = "densify up to this overlap"});
    v.Double("min_gain_rate", min_gain_rate,
             {.min = 0,
              .max = 1,
              .help = "keep a denser network only if its visibility rate is "
                      "this much higher (0.03 = 3 percentage points)"});
    v.Int("look_ahead", look_ahead,
          {.min = 0,
           .max = 10,
           .help = "steps tried after one that gained too little"});
    v.Double(
        "max_growth", max_growth,
        {.min = 0.01,
         .max = 100,
         .help =
             "refuse a step that adds this fraction of viewpoints or more"});
  }
  void CheckCrossFields(params::ValidateVisitor& v) const {
    if (start_overlap > max_overlap)
      v.Fail("start_overlap", "must not exceed max_overlap");
    if (!(overlap_step > 0)) v.Fail("overlap_step", "must be > 0");
  }
  absl::Status Validate() const { return params::ValidateParams(*this); }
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
using NetworkAtOverlap = std::function<absl::StatusOr<
    std::pair<ClusterNetwork, visibility::VisibilityReport>>(double overlap)>;

absl::StatusOr<DensifiedNetwork> Densify(const NetworkAtOverlap& network_at,
                                         const DensifyParams& params,
                                         const CancelToken& cancel);

}  // namespace vantage::viewpoints
