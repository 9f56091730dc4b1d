#include "core/viewpoints/view_selection.h"

#include <Eigen/Geometry>
#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdint>
#include <limits>
#include <numeric>
#include <optional>
#include <queue>
#include <string>
#include <unordered_map>
#include <utility>

#include "absl/status/status.h"
#include "absl/strings/str_cat.h"
#include "core/viewpoints/precision.h"

namespace vantage::viewpoints {

namespace {

using visibility::Observation;
using visibility::SampleState;
using visibility::SurfaceSample;
using visibility::ViewPose;

constexpr double kPi = 3.14159265358979323846;
// Counted views kept per sample beyond min_views, for the ellipsoids
// (view_selection.h: "min_views + 3").
constexpr int kExtraCounted = 3;
constexpr int kMaxMinViews = 60;

class Timer {
 public:
  explicit Timer(SelectionStats* stats)
      : stats_(stats), start_(std::chrono::steady_clock::now()) {}
  ~Timer() {
    stats_->seconds +=
        std::chrono::duration<double>(std::chrono::steady_clock::now() - start_)
            .count();
  }

 private:
  SelectionStats* stats_;
  std::chrono::steady_clock::time_point start_;
};

absl::Status CheckObservations(std::span<const Observation> seen, size_t n,
                               const char* what, size_t index) {
  for (const Observation& o : seen) {
    if (o.sample < 0 || static_cast<size_t>(o.sample) >= n) {
      return absl::InvalidArgumentError(absl::StrCat(
          what, " ", index, " observes sample ", o.sample, " of ", n));
    }
  }
  return absl::OkStatus();
}

enum class Needs { kNothing, kRefine, kCallbacks };

absl::Status ValidateProblem(const SelectionProblem& p,
                             const SelectionParams& params, Needs needs) {
  const CoverageRules& r = params.rules;
  if (r.min_views < 1 || r.min_views > kMaxMinViews) {
    return absl::InvalidArgumentError(absl::StrCat(
        "min_views must be in 1..", kMaxMinViews, ", got ", r.min_views));
  }
  if (!(r.max_incidence_rad >= 0) || !(r.min_parallax_rad >= 0) ||
      !(r.min_baseline_m >= 0) || !std::isfinite(r.min_baseline_m)) {
    return absl::InvalidArgumentError(
        "coverage rules: incidence, parallax and baseline must be >= 0");
  }
  if (!(params.target_coverage >= 0 && params.target_coverage <= 1)) {
    return absl::InvalidArgumentError("target_coverage must be in [0, 1]");
  }
  if (!(params.redundancy_overlap >= 0 && params.redundancy_overlap <= 1)) {
    return absl::InvalidArgumentError("redundancy_overlap must be in [0, 1]");
  }
  if (!(params.sigma_px > 0) || !std::isfinite(params.sigma_px)) {
    return absl::InvalidArgumentError("sigma_px must be positive");
  }
  if (!(params.precision_threshold_m >= 0) || params.refine_rounds < 0 ||
      !(params.refine_step_m >= 0) || !(params.refine_angle_rad >= 0) ||
      params.max_views < 0 || !(params.sample_spacing_m >= 0) ||
      params.supplement_rounds < 0 ||
      !(params.theta_p_rad >= 0 && params.theta_p_rad < kPi / 2)) {
    return absl::InvalidArgumentError(
        "selection params: thresholds, steps and counts must be >= 0 and "
        "theta_p below 90 deg");
  }
  if (!(p.view_distance_m > 0) || !std::isfinite(p.view_distance_m)) {
    return absl::InvalidArgumentError("view_distance_m must be positive");
  }
  if (p.candidate_seen.size() != p.candidates.size()) {
    return absl::InvalidArgumentError(
        absl::StrCat(p.candidates.size(), " candidates but ",
                     p.candidate_seen.size(), " observation lists"));
  }
  if (p.prior_seen.size() != p.prior_views.size()) {
    return absl::InvalidArgumentError(
        absl::StrCat(p.prior_views.size(), " prior views but ",
                     p.prior_seen.size(), " observation lists"));
  }
  const size_t n = p.samples.size();
  for (size_t c = 0; c < p.candidate_seen.size(); ++c) {
    if (auto s = CheckObservations(p.candidate_seen[c], n, "candidate", c);
        !s.ok()) {
      return s;
    }
  }
  for (size_t c = 0; c < p.prior_seen.size(); ++c) {
    if (auto s = CheckObservations(p.prior_seen[c], n, "prior view", c);
        !s.ok()) {
      return s;
    }
  }
  const bool need_see = needs == Needs::kCallbacks ||
                        (needs == Needs::kRefine && params.refine_rounds > 0);
  if (need_see && (!p.see || !p.admissible)) {
    return absl::InvalidArgumentError(
        "the problem needs `see` and `admissible` callbacks");
  }
  return absl::OkStatus();
}

absl::Status ValidateViews(const SelectionProblem& p,
                           std::span<const PlannedView> views) {
  for (size_t v = 0; v < views.size(); ++v) {
    if (auto s = CheckObservations(views[v].seen, p.samples.size(), "view", v);
        !s.ok()) {
      return s;
    }
  }
  return absl::OkStatus();
}

void SortBySample(std::vector<Observation>* obs) {
  if (!std::is_sorted(obs->begin(), obs->end(),
                      [](const Observation& a, const Observation& b) {
                        return a.sample < b.sample;
                      })) {
    std::sort(obs->begin(), obs->end(),
              [](const Observation& a, const Observation& b) {
                return a.sample < b.sample;
              });
  }
}

// Points in a uniform grid of cubes, for neighbour queries in O(1) per
// point (baseline rule, patches, spacing). Sparse: only occupied cells.
class PointGrid {
 public:
  explicit PointGrid(double cell) : inv_(cell > 0 ? 1.0 / cell : 0) {}

  void Insert(const Eigen::Vector3d& p, int32_t id) {
    cells_[Key(Cell(p))].push_back(id);
  }
  // Calls f(id) for every point in the cells within `rings` cells of p's.
  template <typename F>
  void ForNear(const Eigen::Vector3d& p, int rings, F&& f) const {
    const Eigen::Vector3i c = Cell(p);
    for (int dx = -rings; dx <= rings; ++dx) {
      for (int dy = -rings; dy <= rings; ++dy) {
        for (int dz = -rings; dz <= rings; ++dz) {
          const auto it = cells_.find(Key(c + Eigen::Vector3i(dx, dy, dz)));
          if (it == cells_.end()) continue;
          for (int32_t id : it->second) f(id);
        }
      }
    }
  }
  bool valid() const { return inv_ > 0; }

 private:
  Eigen::Vector3i Cell(const Eigen::Vector3d& p) const {
    return (p * inv_).array().floor().cast<int>();
  }
  static uint64_t Key(const Eigen::Vector3i& c) {
    // 21 bits per axis (wraps far away; collisions only merge cells, and
    // callers re-check distances).
    const auto u = [](int v) {
      return static_cast<uint64_t>(static_cast<uint32_t>(v) & 0x1fffff);
    };
    return u(c.x()) | (u(c.y()) << 21) | (u(c.z()) << 42);
  }
  double inv_;
  std::unordered_map<uint64_t, std::vector<int32_t>> cells_;
};

// What one pose would do to the network (002 eq. 4 and the gain).
struct Effect {
  int gain = 0;          // targets it raises while below min_views
  int seen_targets = 0;  // targets it sees within the incidence bound
  int counted = 0;       // samples (any state) it would be counted for
  double sin_psi = 0;    // sum of sin psi over counted samples with an
                         // ellipsoid (>= 2 counted views)
  // 002 eq. 4 as used here: f_p = gain / |targets seen| plus the sum of
  // sin psi to the current major axes.
  double Objective() const {
    return (seen_targets > 0 ? static_cast<double>(gain) / seen_targets : 0.0) +
           sin_psi;
  }
};

// The network being built: poses in list order (priors first) and, per
// sample, the first `cap` counted views with the ellipsoid they give.
// Memory: samples * (cap * 4 + 20) bytes.
class Network {
 public:
  Network(std::span<const SurfaceSample> samples, const SelectionParams& p,
          const CameraModel& camera)
      : samples_(samples),
        params_(p),
        camera_(camera),
        cap_(p.rules.min_views + kExtraCounted),
        counted_(samples.size() * cap_, -1),
        count_(samples.size(), 0),
        stale_(samples.size(), 0),
        major_(samples.size(), Eigen::Vector3f::Zero()),
        semi_major_(samples.size(), std::numeric_limits<float>::quiet_NaN()),
        baseline_grid_(p.rules.min_baseline_m),
        cos_parallax_(std::cos(p.rules.min_parallax_rad)) {
    // A byte per sample: the gain loops touch it for every observation,
    // and the samples themselves (56 bytes each) would not stay in cache.
    target_.resize(samples.size());
    for (size_t i = 0; i < samples.size(); ++i) {
      target_[i] = samples[i].state == SampleState::kTarget;
      targets_ += target_[i];
    }
  }

  int targets() const { return targets_; }
  int covered() const { return covered_; }
  int views() const { return static_cast<int>(positions_.size()); }
  int count(int32_t s) const { return count_[s]; }
  // The ellipsoid of s from its counted views, computed when first asked
  // for after its counted views changed (stage 1 without refinement never
  // needs one).
  bool has_ellipsoid(int32_t s) const {
    if (count_[s] < 2) return false;
    if (stale_[s]) UpdateEllipsoid(s);
    return std::isfinite(semi_major_[s]);
  }
  float semi_major(int32_t s) const {
    return has_ellipsoid(s) ? semi_major_[s]
                            : std::numeric_limits<float>::quiet_NaN();
  }
  Eigen::Vector3d major(int32_t s) const {
    has_ellipsoid(s);
    return major_[s].cast<double>();
  }
  bool IsTarget(int32_t s) const { return target_[s] != 0; }
  bool WithinIncidence(const Observation& o) const {
    return o.incidence_rad <= params_.rules.max_incidence_rad;
  }

  // Whether a view at `pos` would be counted next for sample s (room in
  // its list and the parallax rule against the views counted so far).
  bool Counts(int32_t s, const Eigen::Vector3d& pos) const {
    const int k = count_[s];
    if (k >= cap_) return false;
    if (!(params_.rules.min_parallax_rad > 0)) return true;
    // ParallaxAdmits with the cosine computed once.
    const Eigen::Vector3d& x = samples_[s].position;
    const Eigen::Vector3d u = pos - x;
    const double lu = u.norm();
    if (!(lu > 0)) return false;
    const int32_t* ids = &counted_[static_cast<size_t>(s) * cap_];
    for (int i = 0; i < k; ++i) {
      const Eigen::Vector3d w = positions_[ids[i]] - x;
      if (u.dot(w) > lu * w.norm() * cos_parallax_) return false;
    }
    return true;
  }

  // The baseline rule (001 constraint 3) against every view so far.
  bool BaselineOk(const Eigen::Vector3d& pos) const {
    if (!baseline_grid_.valid()) return true;
    const double b = params_.rules.min_baseline_m;
    bool ok = true;
    baseline_grid_.ForNear(pos, 1, [&](int32_t id) {
      if ((positions_[id] - pos).squaredNorm() < b * b) ok = false;
    });
    return ok;
  }

  // The gain alone (CELF's marginal gain): O(|obs| * counted).
  int Gain(const Eigen::Vector3d& pos, std::span<const Observation> obs) const {
    int gain = 0;
    for (const Observation& o : obs) {
      if (!IsTarget(o.sample) || !WithinIncidence(o)) continue;
      if (count_[o.sample] >= params_.rules.min_views) continue;
      if (Counts(o.sample, pos)) ++gain;
    }
    return gain;
  }

  Effect Evaluate(const Eigen::Vector3d& pos,
                  std::span<const Observation> obs) const {
    Effect e;
    for (const Observation& o : obs) {
      if (!WithinIncidence(o)) continue;
      const bool target = IsTarget(o.sample);
      if (target) ++e.seen_targets;
      if (!Counts(o.sample, pos)) continue;
      ++e.counted;
      if (target && count_[o.sample] < params_.rules.min_views) ++e.gain;
      if (target && has_ellipsoid(o.sample)) {
        const Eigen::Vector3d ray = pos - samples_[o.sample].position;
        const double len = ray.norm();
        if (len > 0) e.sin_psi += major(o.sample).cross(ray).norm() / len;
      }
    }
    return e;
  }

  // The semi-major axis of s if a view at `pose` were counted for it too
  // (NaN when still undefined).
  double SemiMajorWith(int32_t s, const ViewPose& pose) const {
    std::vector<ViewPose> poses = CountedPoses(s);
    poses.push_back(pose);
    const auto e = IntersectionEllipsoid(samples_[s].position, poses, camera_,
                                         params_.sigma_px);
    return e ? e->semi_axes(0) : std::numeric_limits<double>::quiet_NaN();
  }

  // Appends a view; updates the counted lists and ellipsoids of the
  // samples it is counted for. Returns its index in the list.
  int Append(const ViewPose& pose, std::span<const Observation> obs) {
    const int id = views();
    poses_.push_back(pose);
    positions_.push_back(pose.position);
    if (baseline_grid_.valid()) baseline_grid_.Insert(pose.position, id);
    for (const Observation& o : obs) {
      if (!WithinIncidence(o) || !Counts(o.sample, pose.position)) continue;
      const int32_t s = o.sample;
      const size_t base = static_cast<size_t>(s) * cap_;
      if (count_[s] > 0 && counted_[base + count_[s] - 1] == id) continue;
      counted_[base + count_[s]] = id;
      ++count_[s];
      if (count_[s] == params_.rules.min_views && IsTarget(s)) ++covered_;
      stale_[s] = 1;
    }
    return id;
  }

 private:
  std::vector<ViewPose> CountedPoses(int32_t s) const {
    std::vector<ViewPose> poses;
    poses.reserve(count_[s] + 1);
    for (int i = 0; i < count_[s]; ++i) {
      poses.push_back(poses_[counted_[static_cast<size_t>(s) * cap_ + i]]);
    }
    return poses;
  }
  void UpdateEllipsoid(int32_t s) const {
    stale_[s] = 0;
    const auto e = IntersectionEllipsoid(samples_[s].position, CountedPoses(s),
                                         camera_, params_.sigma_px);
    semi_major_[s] = e ? static_cast<float>(e->semi_axes(0))
                       : std::numeric_limits<float>::quiet_NaN();
    if (e) major_[s] = e->axes.col(0).cast<float>();
  }

  std::span<const SurfaceSample> samples_;
  const SelectionParams& params_;
  const CameraModel& camera_;
  int cap_;
  std::vector<int32_t> counted_;  // samples x cap_, view ids
  std::vector<uint8_t> count_;
  std::vector<uint8_t> target_;
  // Ellipsoid cache (mutable: filled on demand by const queries; the
  // network is used from one thread).
  mutable std::vector<uint8_t> stale_;
  mutable std::vector<Eigen::Vector3f> major_;
  mutable std::vector<float> semi_major_;
  std::vector<ViewPose> poses_;
  std::vector<Eigen::Vector3d> positions_;
  PointGrid baseline_grid_;
  double cos_parallax_;
  int targets_ = 0;
  int covered_ = 0;
};

Network NetworkOf(const SelectionProblem& problem,
                  std::span<const PlannedView> views,
                  const SelectionParams& params) {
  Network net(problem.samples, params, problem.camera);
  for (size_t i = 0; i < problem.prior_views.size(); ++i) {
    net.Append(problem.prior_views[i], problem.prior_seen[i]);
  }
  for (const PlannedView& v : views) net.Append(v.pose, v.seen);
  return net;
}

int NeededCovered(int targets, double target_coverage) {
  return static_cast<int>(std::ceil(target_coverage * targets - 1e-9));
}

// A pose moved along one of the five pattern-search coordinates: x, y, z
// along the view's own frame (right, image up, backwards) or heading or
// pitch.
ViewPose Perturbed(const ViewPose& p, int coordinate, double delta) {
  ViewPose q = p;
  if (coordinate < 3) {
    const Eigen::Matrix3d r =
        visibility::WorldToCamera(p.heading_rad, p.pitch_rad);
    q.position += delta * r.row(coordinate).transpose();
  } else if (coordinate == 3) {
    q.heading_rad = std::remainder(p.heading_rad + delta, 2 * kPi);
  } else {
    q.pitch_rad = std::clamp(p.pitch_rad + delta, -kPi / 2, kPi / 2);
  }
  return q;
}

// The local refinement after a pick (002 sec. 2.1; 001 sec. 2.2 eq. 4): a
// compass search over the five coordinates with halving steps; a move is
// taken when eq. 4 improves, the view still gains at least as many samples
// as the pick, stays near view_distance_m from its anchor and passes the
// baseline rule and `admissible`.
bool Refine(const Network& net, const SelectionProblem& problem,
            const SelectionParams& params, const CancelToken& cancel,
            int32_t anchor, ViewPose* pose, std::vector<Observation>* obs) {
  const int gain0 = net.Gain(pose->position, *obs);
  double best = net.Evaluate(pose->position, *obs).Objective();
  const bool has_anchor =
      anchor >= 0 && static_cast<size_t>(anchor) < problem.samples.size();
  const auto deviation = [&](const Eigen::Vector3d& p) {
    return has_anchor ? std::abs((p - problem.samples[anchor].position).norm() -
                                 problem.view_distance_m)
                      : 0.0;
  };
  // "About view_distance_m": within 10 % (or a refinement step), or no
  // farther off than the candidate was.
  const double tolerance =
      std::max({params.refine_step_m, 0.1 * problem.view_distance_m,
                deviation(pose->position)});
  bool improved = false;
  double step_m = params.refine_step_m;
  double step_rad = params.refine_angle_rad;
  for (int round = 0; round < params.refine_rounds; ++round) {
    for (int k = 0; k < 5; ++k) {
      const double step = k < 3 ? step_m : step_rad;
      if (!(step > 0)) continue;
      for (double sign : {1.0, -1.0}) {
        // Each trial costs a `see`: poll between them (the caller returns
        // Cancelled).
        if (cancel.IsCancelled()) return improved;
        const ViewPose trial = Perturbed(*pose, k, sign * step);
        if (deviation(trial.position) > tolerance) continue;
        if (!net.BaselineOk(trial.position)) continue;
        std::vector<Observation> trial_obs = problem.see(trial);
        const Effect e = net.Evaluate(trial.position, trial_obs);
        if (e.gain < gain0 || !(e.Objective() > best + 1e-9)) continue;
        if (!problem.admissible(trial, trial_obs)) continue;
        *pose = trial;
        *obs = std::move(trial_obs);
        best = e.Objective();
        improved = true;
        break;
      }
    }
    step_m *= 0.5;
    step_rad *= 0.5;
  }
  return improved;
}

ViewPose LookingAt(const Eigen::Vector3d& target, const Eigen::Vector3d& from) {
  ViewPose p;
  p.position = from;
  visibility::HeadingPitchOf(target - from, &p.heading_rad, &p.pitch_rad);
  return p;
}

// Two unit vectors completing `n` to an orthonormal frame.
std::pair<Eigen::Vector3d, Eigen::Vector3d> Tangents(const Eigen::Vector3d& n) {
  const Eigen::Vector3d helper = std::abs(n.z()) < 0.9
                                     ? Eigen::Vector3d::UnitZ()
                                     : Eigen::Vector3d::UnitX();
  const Eigen::Vector3d t1 = n.cross(helper).normalized();
  return {t1, n.cross(t1)};
}

}  // namespace

absl::StatusOr<std::vector<PlannedView>> SelectForCompleteness(
    const SelectionProblem& problem, const SelectionParams& params,
    const CancelToken& cancel, ProgressSink& progress, SelectionStats* stats) {
  SelectionStats local;
  if (stats == nullptr) stats = &local;
  const Timer timer(stats);
  if (auto s = ValidateProblem(problem, params, Needs::kRefine); !s.ok()) {
    return s;
  }
  Network net(problem.samples, params, problem.camera);
  for (size_t i = 0; i < problem.prior_views.size(); ++i) {
    net.Append(problem.prior_views[i], problem.prior_seen[i]);
  }
  const int needed = NeededCovered(net.targets(), params.target_coverage);
  std::vector<PlannedView> picked;
  if (net.covered() >= needed) {
    stats->target_reached = true;
    return picked;
  }

  // CELF (Leskovec et al. 2007): the gain of a candidate never grows as
  // views are added (a sample's counted views and the views it must have
  // parallax with only grow, and the baseline rule only excludes more), so
  // a gain computed earlier is an upper bound; only the top of the heap is
  // recomputed. Ties go to the lower index, as in a plain greedy scan, so
  // the picks equal plain greedy's.
  struct Entry {
    int gain;
    int32_t candidate;
    int stamp;  // picks made when `gain` was computed
  };
  const auto lower = [](const Entry& a, const Entry& b) {
    return a.gain != b.gain ? a.gain < b.gain : a.candidate > b.candidate;
  };
  std::priority_queue<Entry, std::vector<Entry>, decltype(lower)> heap(lower);
  const auto candidate_gain = [&](int32_t c) {
    ++stats->gain_evaluations;
    const ViewPose& pose = problem.candidates[c].pose;
    if (!net.BaselineOk(pose.position)) return 0;
    return net.Gain(pose.position, problem.candidate_seen[c]);
  };
  for (size_t c = 0; c < problem.candidates.size(); ++c) {
    if (c % 1024 == 0) {
      if (cancel.IsCancelled()) return absl::CancelledError();
      progress.Report("select", 0.0,
                      absl::StrCat("first gains: ", c, " of ",
                                   problem.candidates.size(), " candidates"));
    }
    const int g = candidate_gain(static_cast<int32_t>(c));
    if (g > 0) heap.push({g, static_cast<int32_t>(c), 0});
  }
  int version = 0;
  int64_t pops = 0;
  while (net.covered() < needed &&
         static_cast<int>(picked.size()) < params.max_views) {
    if (++pops % 256 == 0 && cancel.IsCancelled()) {
      return absl::CancelledError();
    }
    if (heap.empty()) break;
    const Entry top = heap.top();
    heap.pop();
    if (top.stamp != version) {
      const int g = candidate_gain(top.candidate);
      if (g > 0) heap.push({g, top.candidate, version});
      continue;
    }
    if (cancel.IsCancelled()) return absl::CancelledError();
    const Candidate& cand = problem.candidates[top.candidate];
    PlannedView view;
    view.pose = cand.pose;
    view.source = cand.source;
    view.anchor_sample = cand.anchor_sample;
    view.seen = problem.candidate_seen[top.candidate];
    if (params.refine_rounds > 0 &&
        Refine(net, problem, params, cancel, cand.anchor_sample, &view.pose,
               &view.seen)) {
      ++stats->refined;
    }
    if (cancel.IsCancelled()) return absl::CancelledError();
    SortBySample(&view.seen);
    net.Append(view.pose, view.seen);
    picked.push_back(std::move(view));
    ++version;
    ++stats->picked;
    progress.Report(
        "select",
        needed > 0 ? std::min(1.0, static_cast<double>(net.covered()) / needed)
                   : 1.0,
        absl::StrCat(picked.size(), " views, ", net.covered(), " of ",
                     net.targets(), " targets covered"));
  }
  stats->target_reached = net.covered() >= needed;
  return picked;
}

absl::StatusOr<std::vector<PlannedView>> AddPrecisionViews(
    const SelectionProblem& problem, std::vector<PlannedView> views,
    const SelectionParams& params, const CancelToken& cancel,
    ProgressSink& progress, SelectionStats* stats) {
  SelectionStats local;
  if (stats == nullptr) stats = &local;
  const Timer timer(stats);
  if (auto s = ValidateProblem(problem, params, Needs::kCallbacks); !s.ok()) {
    return s;
  }
  if (auto s = ValidateViews(problem, views); !s.ok()) return s;
  Network net = NetworkOf(problem, views, params);
  // Worst first (002 sec. 2.2): the targets whose semi-major axis exceeds
  // the threshold.
  std::vector<int32_t> low;
  for (size_t s = 0; s < problem.samples.size(); ++s) {
    const auto i = static_cast<int32_t>(s);
    if (net.IsTarget(i) && net.has_ellipsoid(i) &&
        net.semi_major(i) > params.precision_threshold_m) {
      low.push_back(i);
    }
  }
  std::stable_sort(low.begin(), low.end(), [&](int32_t a, int32_t b) {
    return net.semi_major(a) > net.semi_major(b);
  });
  const double cos_theta = std::cos(params.theta_p_rad);
  for (size_t li = 0; li < low.size(); ++li) {
    if (cancel.IsCancelled()) return absl::CancelledError();
    if (static_cast<int>(views.size()) >= params.max_views) break;
    const int32_t s = low[li];
    if (li % 16 == 0) {
      progress.Report("precision", static_cast<double>(li) / low.size(),
                      absl::StrCat(stats->precision_added, " views added"));
    }
    // A view added for a worse sample may have fixed this one already.
    const double current = net.semi_major(s);
    if (!(current > params.precision_threshold_m)) continue;
    const Eigen::Vector3d& x = problem.samples[s].position;
    const Eigen::Vector3d& normal = problem.samples[s].normal;
    const Eigen::Vector3d axis = net.major(s);
    // Rays perpendicular to the major axis (sin psi = 1, 002 Fig. 4) within
    // theta_p of the normal; when that plane misses the cone (the major
    // axis near the normal), the cone's rim directions nearest to it.
    std::vector<Eigen::Vector3d> dirs;
    const auto [e1, e2] = Tangents(axis);
    for (int k = 0; k < 24; ++k) {
      const double phi = k * kPi / 12;
      const Eigen::Vector3d u = std::cos(phi) * e1 + std::sin(phi) * e2;
      if (u.dot(normal) >= cos_theta - 1e-12) dirs.push_back(u);
    }
    if (dirs.empty()) {
      const auto [t1, t2] = Tangents(normal);
      std::vector<std::pair<double, Eigen::Vector3d>> rim;
      for (int k = 0; k < 24; ++k) {
        const double phi = k * kPi / 12;
        const Eigen::Vector3d u =
            (cos_theta * normal + std::sin(params.theta_p_rad) *
                                      (std::cos(phi) * t1 + std::sin(phi) * t2))
                .normalized();
        rim.emplace_back(-axis.cross(u).norm(), u);
      }
      std::stable_sort(
          rim.begin(), rim.end(),
          [](const auto& a, const auto& b) { return a.first < b.first; });
      for (int k = 0; k < 3; ++k) dirs.push_back(rim[k].second);
    }
    std::optional<ViewPose> best_pose;
    std::vector<Observation> best_obs;
    double best_f = -1;
    for (const Eigen::Vector3d& u : dirs) {
      const ViewPose pose = LookingAt(x, x + problem.view_distance_m * u);
      if (!net.BaselineOk(pose.position)) continue;
      std::vector<Observation> obs = problem.see(pose);
      const auto it = std::lower_bound(
          obs.begin(), obs.end(), s,
          [](const Observation& o, int32_t v) { return o.sample < v; });
      if (it == obs.end() || it->sample != s || !net.WithinIncidence(*it) ||
          !net.Counts(s, pose.position)) {
        continue;
      }
      if (!(net.SemiMajorWith(s, pose) < current)) continue;
      const double f = net.Evaluate(pose.position, obs).Objective();
      if (!(f > best_f)) continue;
      if (!problem.admissible(pose, obs)) continue;
      best_f = f;
      best_pose = pose;
      best_obs = std::move(obs);
    }
    if (!best_pose) continue;
    net.Append(*best_pose, best_obs);
    PlannedView v;
    v.pose = *best_pose;
    v.source = ViewSource::kPrecision;
    v.anchor_sample = s;
    v.seen = std::move(best_obs);
    SortBySample(&v.seen);
    views.push_back(std::move(v));
    ++stats->precision_added;
  }
  progress.Report("precision", 1.0,
                  absl::StrCat(stats->precision_added, " views added"));
  return views;
}

absl::StatusOr<std::vector<PlannedView>> RemoveRedundant(
    const SelectionProblem& problem, std::vector<PlannedView> views,
    const SelectionParams& params, const CancelToken& cancel,
    ProgressSink& progress, SelectionStats* stats) {
  SelectionStats local;
  if (stats == nullptr) stats = &local;
  const Timer timer(stats);
  if (auto s = ValidateProblem(problem, params, Needs::kNothing); !s.ok()) {
    return s;
  }
  if (auto s = ValidateViews(problem, views); !s.ok()) return s;
  const auto samples = problem.samples;
  const size_t n = samples.size();
  const size_t np = problem.prior_views.size();
  const size_t nv = np + views.size();
  const CoverageRules& rules = params.rules;
  std::vector<const ViewPose*> pose(nv);
  std::vector<const std::vector<Observation>*> seen(nv);
  for (size_t i = 0; i < np; ++i) {
    pose[i] = &problem.prior_views[i];
    seen[i] = &problem.prior_seen[i];
  }
  for (size_t i = 0; i < views.size(); ++i) {
    pose[np + i] = &views[i].pose;
    seen[np + i] = &views[i].seen;
  }
  // Per sample, the views seeing it within the incidence bound in list
  // order (CSR): removing a view changes the counts of its own samples
  // only, recounted from these.
  std::vector<int32_t> start(n + 1, 0);
  for (size_t v = 0; v < nv; ++v) {
    for (const Observation& o : *seen[v]) {
      if (o.incidence_rad <= rules.max_incidence_rad) ++start[o.sample + 1];
    }
  }
  for (size_t s = 0; s < n; ++s) start[s + 1] += start[s];
  std::vector<int32_t> observers(start[n]);
  {
    std::vector<int32_t> fill(start.begin(), start.end() - 1);
    for (size_t v = 0; v < nv; ++v) {
      for (const Observation& o : *seen[v]) {
        if (o.incidence_rad <= rules.max_incidence_rad) {
          observers[fill[o.sample]++] = static_cast<int32_t>(v);
        }
      }
    }
  }
  std::vector<uint8_t> removed(nv, 0);
  std::vector<Eigen::Vector3d> kept;
  std::vector<ViewPose> kept_poses;
  // The counting rule for one sample over the views not removed; fills
  // kept_poses with the counted views.
  const auto recount = [&](int32_t s) {
    kept.clear();
    kept_poses.clear();
    for (int32_t i = start[s]; i < start[s + 1]; ++i) {
      const int32_t v = observers[i];
      if (removed[v]) continue;
      // A duplicate observation (adjacent: the lists are in view order).
      if (i > start[s] && observers[i - 1] == v) continue;
      if (!ParallaxAdmits(samples[s].position, pose[v]->position, kept,
                          rules.min_parallax_rad)) {
        continue;
      }
      kept.push_back(pose[v]->position);
      kept_poses.push_back(*pose[v]);
    }
    return static_cast<int>(kept.size());
  };
  const auto semi_major_of_kept = [&](int32_t s) {
    if (kept_poses.size() < 2) return std::numeric_limits<double>::infinity();
    const auto e = IntersectionEllipsoid(samples[s].position, kept_poses,
                                         problem.camera, params.sigma_px);
    return e ? e->semi_axes(0) : std::numeric_limits<double>::infinity();
  };
  std::vector<int> count(n);
  for (size_t s = 0; s < n; ++s) count[s] = recount(static_cast<int32_t>(s));
  // Seen by a view = observed within the incidence bound; "seen by others"
  // (003 sec. 2.4) = observed so by another view still in the network.
  std::vector<int> observed(n);
  for (size_t s = 0; s < n; ++s) observed[s] = start[s + 1] - start[s];
  const auto is_target = [&](int32_t s) {
    return samples[s].state == SampleState::kTarget;
  };
  struct Overlap {
    int targets = 0;
    int shared = 0;
  };
  const auto overlap_of = [&](size_t v) {
    Overlap o;
    for (const Observation& ob : *seen[v]) {
      if (!(ob.incidence_rad <= rules.max_incidence_rad) ||
          !is_target(ob.sample)) {
        continue;
      }
      ++o.targets;
      if (observed[ob.sample] > 1) ++o.shared;
    }
    return o;
  };
  // Removal order: increasing unique contribution (targets only this view
  // sees), then fewer targets seen, then later views first.
  std::vector<std::pair<std::pair<int, int>, int>> order;
  for (size_t i = 0; i < views.size(); ++i) {
    const Overlap o = overlap_of(np + i);
    order.push_back({{o.targets - o.shared, o.targets}, -static_cast<int>(i)});
  }
  std::sort(order.begin(), order.end());
  for (size_t k = 0; k < order.size(); ++k) {
    if (cancel.IsCancelled()) return absl::CancelledError();
    if (k % 16 == 0) {
      progress.Report("redundancy", static_cast<double>(k) / order.size(),
                      absl::StrCat(stats->redundant_removed, " removed"));
    }
    const size_t v = np + static_cast<size_t>(-order[k].second);
    const Overlap o = overlap_of(v);
    if (o.targets > 0 &&
        static_cast<double>(o.shared) < params.redundancy_overlap * o.targets) {
      continue;
    }
    removed[v] = 1;
    bool keep = false;
    std::vector<std::pair<int32_t, int>> changed;
    for (const Observation& ob : *seen[v]) {
      const int32_t s = ob.sample;
      if (!is_target(s)) continue;
      const bool covered = count[s] >= rules.min_views;
      double before = 0;
      if (covered) {
        // The precision a covered target had, to keep it within the
        // threshold (AddPrecisionViews's work must survive this filter).
        removed[v] = 0;
        recount(s);
        before = semi_major_of_kept(s);
        removed[v] = 1;
      }
      const int after = recount(s);
      if (covered && after < rules.min_views) {
        keep = true;
        break;
      }
      if (covered && before <= params.precision_threshold_m &&
          semi_major_of_kept(s) > params.precision_threshold_m) {
        keep = true;
        break;
      }
      changed.push_back({s, after});
    }
    if (keep) {
      removed[v] = 0;
      continue;
    }
    for (const auto& [s, c] : changed) count[s] = c;
    for (const Observation& ob : *seen[v]) {
      if (ob.incidence_rad <= rules.max_incidence_rad) --observed[ob.sample];
    }
    // Non-target samples keep their counts up to date too.
    for (const Observation& ob : *seen[v]) {
      if (!is_target(ob.sample)) count[ob.sample] = recount(ob.sample);
    }
    ++stats->redundant_removed;
  }
  std::vector<PlannedView> out;
  out.reserve(views.size() - stats->redundant_removed);
  for (size_t i = 0; i < views.size(); ++i) {
    if (!removed[np + i]) out.push_back(std::move(views[i]));
  }
  progress.Report("redundancy", 1.0,
                  absl::StrCat(stats->redundant_removed, " removed"));
  return out;
}

namespace {

// Mean nearest-neighbour distance over a strided subset of the samples.
double EstimateSpacing(std::span<const SurfaceSample> samples) {
  if (samples.size() < 2) return 0;
  Eigen::Vector3d lo = samples[0].position, hi = lo;
  for (const SurfaceSample& s : samples) {
    lo = lo.cwiseMin(s.position);
    hi = hi.cwiseMax(s.position);
  }
  // Samples on a surface of extent L are about L / sqrt(n) apart.
  const double cell = std::max(
      (hi - lo).norm() / std::sqrt(static_cast<double>(samples.size())), 1e-6);
  PointGrid grid(cell);
  for (size_t i = 0; i < samples.size(); ++i) {
    grid.Insert(samples[i].position, static_cast<int32_t>(i));
  }
  const size_t stride = std::max<size_t>(1, samples.size() / 2000);
  double sum = 0;
  int found = 0;
  for (size_t i = 0; i < samples.size(); i += stride) {
    const Eigen::Vector3d& p = samples[i].position;
    for (int rings = 1; rings <= 4; ++rings) {
      double best = std::numeric_limits<double>::infinity();
      grid.ForNear(p, rings, [&](int32_t j) {
        if (static_cast<size_t>(j) == i) return;
        best = std::min(best, (samples[j].position - p).norm());
      });
      // Exact once the nearest lies within the searched rings.
      if (best <= rings * cell) {
        sum += best;
        ++found;
        break;
      }
    }
  }
  return found > 0 ? sum / found : cell;
}

}  // namespace

absl::StatusOr<std::vector<PlannedView>> SupplementMissed(
    const SelectionProblem& problem, std::vector<PlannedView> views,
    const SelectionParams& params, const CancelToken& cancel,
    ProgressSink& progress, SelectionStats* stats) {
  SelectionStats local;
  if (stats == nullptr) stats = &local;
  const Timer timer(stats);
  if (auto s = ValidateProblem(problem, params, Needs::kCallbacks); !s.ok()) {
    return s;
  }
  if (auto s = ValidateViews(problem, views); !s.ok()) return s;
  const auto samples = problem.samples;
  if (samples.empty()) return views;
  Network net = NetworkOf(problem, views, params);
  double spacing = params.sample_spacing_m > 0 ? params.sample_spacing_m
                                               : EstimateSpacing(samples);
  // A single sample has no spacing; it is a patch of its own anyway.
  if (!(spacing > 0)) spacing = 1.0;
  const double link = 2 * spacing;
  std::vector<uint8_t> in_patch(samples.size(), 0);
  for (int round = 0; round < params.supplement_rounds; ++round) {
    std::vector<int32_t> missed;
    for (size_t s = 0; s < samples.size(); ++s) {
      const auto i = static_cast<int32_t>(s);
      if (net.IsTarget(i) && net.count(i) < params.rules.min_views) {
        missed.push_back(i);
      }
    }
    if (missed.empty() || !(link > 0)) break;
    // Patches: connected components of the missed samples under "closer
    // than twice the spacing" (a grid of link-sized cells: O(missed)).
    PointGrid grid(link);
    for (size_t k = 0; k < missed.size(); ++k) {
      grid.Insert(samples[missed[k]].position, static_cast<int32_t>(k));
    }
    std::vector<int32_t> patch_of(missed.size(), -1);
    std::vector<std::vector<int32_t>> patches;
    for (size_t k = 0; k < missed.size(); ++k) {
      if (patch_of[k] >= 0) continue;
      const auto id = static_cast<int32_t>(patches.size());
      patches.emplace_back();
      std::vector<int32_t> stack = {static_cast<int32_t>(k)};
      patch_of[k] = id;
      while (!stack.empty()) {
        const int32_t a = stack.back();
        stack.pop_back();
        patches[id].push_back(missed[a]);
        const Eigen::Vector3d& pa = samples[missed[a]].position;
        grid.ForNear(pa, 1, [&](int32_t b) {
          if (patch_of[b] >= 0) return;
          if ((samples[missed[b]].position - pa).squaredNorm() > link * link) {
            return;
          }
          patch_of[b] = id;
          stack.push_back(b);
        });
      }
    }
    int added = 0;
    for (size_t pi = 0; pi < patches.size(); ++pi) {
      if (cancel.IsCancelled()) return absl::CancelledError();
      if (static_cast<int>(views.size()) >= params.max_views) break;
      progress.Report("supplement",
                      (round + static_cast<double>(pi) / patches.size()) /
                          std::max(1, params.supplement_rounds),
                      absl::StrCat(stats->supplemented, " views added, ",
                                   missed.size(), " samples missed"));
      const std::vector<int32_t>& patch = patches[pi];
      Eigen::Vector3d centroid = Eigen::Vector3d::Zero();
      Eigen::Vector3d normal = Eigen::Vector3d::Zero();
      int still_missed = 0;
      for (int32_t s : patch) {
        centroid += samples[s].position;
        normal += samples[s].normal;
        // A view added for an earlier patch this round may have covered
        // some of this one: only samples still missed ask for a view.
        if (net.count(s) < params.rules.min_views) {
          in_patch[s] = 1;
          ++still_missed;
        }
      }
      if (still_missed == 0) continue;
      centroid /= static_cast<double>(patch.size());
      const double nn = normal.norm();
      std::optional<ViewPose> found;
      std::vector<Observation> found_obs;
      if (nn > 1e-6 * static_cast<double>(patch.size())) {
        normal /= nn;
        const auto [t1, t2] = Tangents(normal);
        // 003 sec. 3.3: from the patch's centroid along its mean normal to
        // the shooting distance; when that pose fails, nearer (down to
        // half) and then tilted up to theta_p.
        const double tilts[] = {0.0, 0.5 * params.theta_p_rad,
                                params.theta_p_rad};
        for (double tilt : tilts) {
          const int azimuths = tilt > 0 ? 6 : 1;
          for (int a = 0; a < azimuths && !found; ++a) {
            const double phi = a * 2 * kPi / azimuths;
            const Eigen::Vector3d u =
                (std::cos(tilt) * normal +
                 std::sin(tilt) * (std::cos(phi) * t1 + std::sin(phi) * t2))
                    .normalized();
            for (int d = 0; d <= 4 && !found; ++d) {
              const double dist = problem.view_distance_m * (1.0 - 0.125 * d);
              const ViewPose pose = LookingAt(centroid, centroid + dist * u);
              if (!net.BaselineOk(pose.position)) continue;
              std::vector<Observation> obs = problem.see(pose);
              bool counts = false;
              for (const Observation& o : obs) {
                if (in_patch[o.sample] && net.WithinIncidence(o) &&
                    net.Counts(o.sample, pose.position)) {
                  counts = true;
                  break;
                }
              }
              if (!counts || !problem.admissible(pose, obs)) continue;
              found = pose;
              found_obs = std::move(obs);
            }
          }
          if (found) break;
        }
      }
      for (int32_t s : patch) in_patch[s] = 0;
      if (!found) continue;
      SortBySample(&found_obs);
      net.Append(*found, found_obs);
      PlannedView v;
      v.pose = *found;
      v.source = ViewSource::kSupplement;
      v.anchor_sample = -1;
      v.seen = std::move(found_obs);
      views.push_back(std::move(v));
      ++stats->supplemented;
      ++added;
    }
    if (added == 0) break;
  }
  progress.Report("supplement", 1.0,
                  absl::StrCat(stats->supplemented, " views added"));
  return views;
}

}  // namespace vantage::viewpoints
