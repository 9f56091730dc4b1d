#include "core/visibility/view_visibility.h"

#include <Eigen/Geometry>
#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <thread>

#include "core/common/strings.h"

namespace vantage::visibility {

namespace {

// A node of the sample hierarchy holds at most this many samples before it
// is split: small enough that a leaf's box hugs the frustum's edge, large
// enough that the box tests cost little next to the samples' own tests.
constexpr int32_t kLeafSize = 32;
constexpr int kMortonBits = 21;  // per axis; 63-bit codes

// Spreads the low 21 bits of v to every third bit.
uint64_t SpreadBits(uint64_t v) {
  v &= 0x1FFFFF;
  v = (v | v << 32) & 0x1F00000000FFFFull;
  v = (v | v << 16) & 0x1F0000FF0000FFull;
  v = (v | v << 8) & 0x100F00F00F00F00Full;
  v = (v | v << 4) & 0x10C30C30C30C30C3ull;
  v = (v | v << 2) & 0x1249249249249249ull;
  return v;
}

struct Item {
  Eigen::Vector3d p;
  Eigen::Vector3d n;
  int32_t index;
};

struct Node {
  Eigen::Vector3d lo, hi;  // tight box of the node's samples
  // When all the node's samples share one normal (a patch of one wall or
  // roof, most nodes on buildings): that normal and the least n.p over
  // them, so a camera behind the patch's plane skips it whole (back-face
  // culling; half the surface faces away from any view).
  Eigen::Vector3d normal = Eigen::Vector3d::Zero();
  double min_np = 0;
  bool planar = false;
  int32_t begin = 0, end = 0;
  int32_t first_child = -1;  // children are contiguous; -1: a leaf
  int32_t children = 0;
};

// The view's culling volume: the image pyramid (shrunk by the margin) cut
// by the range shell. Planes are n.(p - o) <= 0 inside.
struct Frustum {
  Eigen::Vector3d o;
  Eigen::Vector3d forward;
  Eigen::Vector3d planes[4];
  double min_d, max_d;

  // False when no point of the box can pass the per-sample tests. Errs on
  // the side of keeping a box (slack): the exact test is per sample.
  bool MayContain(const Eigen::Vector3d& lo, const Eigen::Vector3d& hi) const {
    const Eigen::Vector3d c = 0.5 * (lo + hi) - o;
    const Eigen::Vector3d e = 0.5 * (hi - lo);
    constexpr double kSlack = 1e-6;  // metres
    // Range: the box's nearest and farthest points from the camera.
    const Eigen::Vector3d near = (c.cwiseAbs() - e).cwiseMax(0.0);
    if (near.squaredNorm() > (max_d + kSlack) * (max_d + kSlack)) return false;
    const Eigen::Vector3d far = c.cwiseAbs() + e;
    if (far.squaredNorm() < (min_d - kSlack) * (min_d - kSlack)) return false;
    // In front: some corner must have positive depth.
    if (forward.dot(c) + forward.cwiseAbs().dot(e) <= -kSlack) return false;
    for (const Eigen::Vector3d& n : planes) {
      if (n.dot(c) - n.cwiseAbs().dot(e) > kSlack) return false;
    }
    return true;
  }
};

// Per-thread buffers reused across views.
struct Candidate {
  int32_t sample;  // the caller's index
  float cos_incidence;
  float distance;
};

struct Scratch {
  Scratch() {
    candidates.reserve(1 << 14);
    targets.reserve(1 << 14);
  }
  std::vector<int32_t> stack;
  std::vector<Candidate> candidates;  // parallel to targets
  std::vector<Eigen::Vector3d> targets;
  std::vector<uint8_t> clear;
  std::vector<Observation> sort_buffer;
};

// Ascending sample index by LSD radix sort on 11-bit digits: linear in the
// view's observations (std::sort of ~10^4 per view cost as much as the
// rays' setup). `bits` covers the largest sample index.
void SortBySample(int bits, std::vector<Observation>* v,
                  std::vector<Observation>* tmp) {
  if (v->size() < 64) {
    std::sort(v->begin(), v->end(),
              [](const Observation& a, const Observation& b) {
                return a.sample < b.sample;
              });
    return;
  }
  constexpr int kDigit = 11;
  tmp->resize(v->size());
  std::vector<Observation>* from = v;
  std::vector<Observation>* to = tmp;
  for (int shift = 0; shift < bits; shift += kDigit) {
    uint32_t count[(1 << kDigit) + 1] = {};
    for (const Observation& o : *from)
      ++count[((static_cast<uint32_t>(o.sample) >> shift) & 0x7FF) + 1];
    for (int k = 1; k <= (1 << kDigit); ++k) count[k] += count[k - 1];
    for (const Observation& o : *from)
      (*to)[count[(static_cast<uint32_t>(o.sample) >> shift) & 0x7FF]++] = o;
    std::swap(from, to);
  }
  if (from != v) std::copy(from->begin(), from->end(), v->begin());
}

}  // namespace

struct ViewVisibility::Impl {
  const RayCaster* caster = nullptr;
  viewpoints::CameraModel camera;
  ViewVisibilityParams params;
  int threads = 1;
  double cos_max_incidence = 0;
  double cos2_max_incidence = 0;
  double tan_x = 0, tan_y = 0;  // image half-extents over focal, margin off
  std::vector<Item> items;      // Morton order
  std::vector<Node> nodes;      // nodes[0] is the root
  int index_bits = 1;           // bit width of the largest sample index

  // Splits items[begin, end) by Morton digits from `level` down; `codes`
  // is parallel to items.
  void Build(int32_t node, int32_t begin, int32_t end, int level,
             const std::vector<uint64_t>& codes) {
    Node& nd = nodes[static_cast<size_t>(node)];
    nd.begin = begin;
    nd.end = end;
    nd.lo = nd.hi = items[static_cast<size_t>(begin)].p;
    nd.normal = items[static_cast<size_t>(begin)].n;
    nd.planar = true;
    nd.min_np = nd.normal.dot(nd.lo);
    for (int32_t i = begin; i < end; ++i) {
      const Item& it = items[static_cast<size_t>(i)];
      nd.lo = nd.lo.cwiseMin(it.p);
      nd.hi = nd.hi.cwiseMax(it.p);
      nd.planar = nd.planar && it.n == nd.normal;
      nd.min_np = std::min(nd.min_np, nd.normal.dot(it.p));
    }
    if (end - begin <= kLeafSize) return;
    // Codes are sorted, so each digit's samples are a contiguous run; skip
    // levels where all samples share the digit (no single-child nodes).
    int32_t bounds[9];
    int groups = 0;
    for (; level >= 0; --level) {
      const int shift = 3 * level;
      groups = 0;
      bounds[0] = begin;
      for (int32_t i = begin + 1; i < end; ++i) {
        if ((codes[static_cast<size_t>(i)] >> shift) !=
            (codes[static_cast<size_t>(i) - 1] >> shift))
          bounds[++groups] = i;
      }
      bounds[++groups] = end;
      if (groups > 1) break;
    }
    if (groups <= 1) return;  // identical codes: one leaf, however many
    const int32_t first = static_cast<int32_t>(nodes.size());
    nodes.resize(nodes.size() + static_cast<size_t>(groups));
    nodes[static_cast<size_t>(node)].first_child = first;
    nodes[static_cast<size_t>(node)].children = groups;
    for (int g = 0; g < groups; ++g)
      Build(first + g, bounds[g], bounds[g + 1], level - 1, codes);
  }

  Frustum MakeFrustum(const CameraFrame& frame) const {
    Frustum f;
    f.o = frame.position();
    const Eigen::Matrix3d& r = frame.rotation();
    const Eigen::Vector3d right = r.row(0).transpose();
    const Eigen::Vector3d up = r.row(1).transpose();
    f.forward = -r.row(2).transpose();
    // |x_cam| <= tan_x * depth  <=>  +-right.d - tan_x * forward.d <= 0.
    f.planes[0] = right - tan_x * f.forward;
    f.planes[1] = -right - tan_x * f.forward;
    f.planes[2] = up - tan_y * f.forward;
    f.planes[3] = -up - tan_y * f.forward;
    f.min_d = params.min_distance_m;
    f.max_d = params.max_distance_m;
    return f;
  }

  // Fills s->candidates/targets with the samples that pass range, facing
  // and image tests, in the hierarchy's (Morton) order. Cost: the nodes
  // whose boxes reach into the frustum plus ~10 ns per sample in them.
  void Candidates(const ViewPose& pose, Scratch* s) const {
    s->candidates.clear();
    s->targets.clear();
    if (items.empty() || !pose.position.allFinite() ||
        !std::isfinite(pose.heading_rad) || !std::isfinite(pose.pitch_rad))
      return;
    const CameraFrame frame(pose, camera);
    const Frustum f = MakeFrustum(frame);
    const Eigen::Matrix3d& r = frame.rotation();
    const double focal = frame.focal_px();
    const double half_w = frame.half_width_px() - params.image_margin_px;
    const double half_h = frame.half_height_px() - params.image_margin_px;
    const double min2 = params.min_distance_m * params.min_distance_m;
    const double max2 = params.max_distance_m * params.max_distance_m;
    s->stack.clear();
    s->stack.push_back(0);
    while (!s->stack.empty()) {
      const Node& nd = nodes[static_cast<size_t>(s->stack.back())];
      s->stack.pop_back();
      if (!f.MayContain(nd.lo, nd.hi)) continue;
      // Every sample has n.(o - p) <= 0: all face away (the per-sample
      // test below would reject each; 1e-9 m keeps this conservative).
      if (nd.planar && nd.normal.dot(f.o) <= nd.min_np - 1e-9) continue;
      if (nd.first_child >= 0) {
        // Reversed so that children pop in Morton order.
        for (int32_t c = nd.children - 1; c >= 0; --c)
          s->stack.push_back(nd.first_child + c);
        continue;
      }
      for (int32_t i = nd.begin; i < nd.end; ++i) {
        const Item& it = items[static_cast<size_t>(i)];
        const Eigen::Vector3d d = it.p - f.o;  // camera -> sample
        const double d2 = d.squaredNorm();
        if (d2 < min2 || d2 > max2) continue;
        // Visual angle (003 sec. 2.3.1): the angle between the normal and
        // the direction to the camera below the maximum, cos > cos_max,
        // squared so that rejections cost no square root or division (the
        // latency that bound this loop); cos_max >= 0 as the angle <= 90.
        const double facing = -it.n.dot(d);
        if (!(facing > 0) || !(facing * facing > cos2_max_incidence * d2))
          continue;
        // Field of view (003 eq. 3): CameraFrame::InImage, |f x_c / z_c| <=
        // half-extent, multiplied out by -z_c > 0.
        const Eigen::Vector3d c = r * d;
        if (!(c.z() < 0)) continue;
        if (!(focal * std::abs(c.x()) <= -c.z() * half_w &&
              focal * std::abs(c.y()) <= -c.z() * half_h))
          continue;
        const double dist = std::sqrt(d2);
        const double cos_inc = facing / dist;
        s->candidates.push_back(
            {it.index, static_cast<float>(cos_inc), static_cast<float>(dist)});
        s->targets.push_back(it.p);
      }
    }
  }

  // Occlusion (003 eq. 2) of the candidates: one coherent batch from the
  // camera, in grid order.
  std::vector<Observation> See(const ViewPose& pose, Scratch* s,
                               int64_t* rays) const {
    Candidates(pose, s);
    std::vector<Observation> out;
    *rays = static_cast<int64_t>(s->targets.size());
    if (s->targets.empty()) return out;
    caster->ClearBatch(pose.position, s->targets, &s->clear, params.ray_eps_m);
    size_t n = 0;
    for (const uint8_t c : s->clear) n += c;
    out.reserve(n);
    for (size_t k = 0; k < s->targets.size(); ++k) {
      if (!s->clear[k]) continue;
      const Candidate& c = s->candidates[k];
      out.push_back(
          {c.sample, std::acos(std::min(1.0f, c.cos_incidence)), c.distance});
    }
    SortBySample(index_bits, &out, &s->sort_buffer);
    return out;
  }
};

ViewVisibility::ViewVisibility(std::unique_ptr<Impl> impl)
    : impl_(std::move(impl)) {}
ViewVisibility::~ViewVisibility() = default;

absl::StatusOr<std::unique_ptr<ViewVisibility>> ViewVisibility::Create(
    const RayCaster& model, std::span<const SurfaceSample> samples,
    const viewpoints::CameraModel& camera, const ViewVisibilityParams& params) {
  if (absl::Status s = camera.Validate(); !s.ok()) return s;
  if (!(params.min_distance_m >= 0) || !std::isfinite(params.min_distance_m) ||
      !(params.max_distance_m > params.min_distance_m) ||
      !std::isfinite(params.max_distance_m)) {
    return absl::InvalidArgumentError(
        StrCat("view visibility needs 0 <= min_distance_m < max_distance_m "
               "(finite), got ",
               params.min_distance_m, " and ", params.max_distance_m));
  }
  if (!(params.max_incidence_rad > 0) ||
      !(params.max_incidence_rad <= 1.5707963267948966)) {
    return absl::InvalidArgumentError(
        StrCat("max_incidence_rad must be in (0, pi/2], got ",
               params.max_incidence_rad));
  }
  const double half_min = 0.5 * std::min(camera.width_px, camera.height_px);
  if (!(params.image_margin_px >= 0) || !(params.image_margin_px < half_min)) {
    return absl::InvalidArgumentError(StrCat("image_margin_px must be in [0, ",
                                             half_min, "), got ",
                                             params.image_margin_px));
  }
  if (params.threads < 0 || params.threads > 1024) {
    return absl::InvalidArgumentError(
        StrCat("threads must be in [0, 1024], got ", params.threads));
  }
  if (!(params.ray_eps_m >= 0) || !(params.ray_eps_m < 1.0)) {
    return absl::InvalidArgumentError(
        StrCat("ray_eps_m must be in [0, 1) m, got ", params.ray_eps_m));
  }
  if (samples.size() > static_cast<size_t>(INT32_MAX)) {
    return absl::InvalidArgumentError("too many samples for int32 indices");
  }
  auto impl = std::make_unique<Impl>();
  impl->caster = &model;
  impl->camera = camera;
  impl->params = params;
  impl->threads =
      params.threads > 0
          ? params.threads
          : std::max(1, static_cast<int>(std::thread::hardware_concurrency()));
  impl->cos_max_incidence = std::cos(params.max_incidence_rad);
  impl->cos2_max_incidence = impl->cos_max_incidence * impl->cos_max_incidence;
  const double focal_px = camera.focal_length_m / camera.pixel_size_m;
  impl->tan_x = (0.5 * camera.width_px - params.image_margin_px) / focal_px;
  impl->tan_y = (0.5 * camera.height_px - params.image_margin_px) / focal_px;

  Eigen::Vector3d lo = Eigen::Vector3d::Constant(1e300), hi = -lo;
  for (size_t i = 0; i < samples.size(); ++i) {
    const SurfaceSample& s = samples[i];
    if (!s.position.allFinite()) {
      return absl::InvalidArgumentError(
          StrCat("sample ", i, " has a non-finite position"));
    }
    if (!s.normal.allFinite() || std::abs(s.normal.norm() - 1.0) > 1e-6) {
      return absl::InvalidArgumentError(
          StrCat("sample ", i, " has a non-unit normal"));
    }
    lo = lo.cwiseMin(s.position);
    hi = hi.cwiseMax(s.position);
  }
  while (impl->index_bits < 31 &&
         (size_t{1} << impl->index_bits) < samples.size())
    ++impl->index_bits;
  if (!samples.empty()) {
    // Morton order: nearby samples are nearby in memory and in the ray
    // batch (coherent rays), and code prefixes are the octree's cells.
    const double extent = std::max(1e-9, (hi - lo).maxCoeff());
    const double scale = static_cast<double>((1 << kMortonBits) - 1) / extent;
    std::vector<std::pair<uint64_t, int32_t>> keyed(samples.size());
    for (size_t i = 0; i < samples.size(); ++i) {
      const Eigen::Vector3d q = (samples[i].position - lo) * scale;
      keyed[i] = {SpreadBits(static_cast<uint64_t>(q.x())) |
                      SpreadBits(static_cast<uint64_t>(q.y())) << 1 |
                      SpreadBits(static_cast<uint64_t>(q.z())) << 2,
                  static_cast<int32_t>(i)};
    }
    std::sort(keyed.begin(), keyed.end());
    std::vector<uint64_t> codes(samples.size());
    impl->items.resize(samples.size());
    for (size_t k = 0; k < keyed.size(); ++k) {
      const SurfaceSample& s = samples[static_cast<size_t>(keyed[k].second)];
      codes[k] = keyed[k].first;
      impl->items[k] = {s.position, s.normal, keyed[k].second};
    }
    impl->nodes.reserve(2 * samples.size() / kLeafSize + 8);
    impl->nodes.emplace_back();
    impl->Build(0, 0, static_cast<int32_t>(samples.size()), kMortonBits - 1,
                codes);
  }
  return std::unique_ptr<ViewVisibility>(new ViewVisibility(std::move(impl)));
}

std::vector<Observation> ViewVisibility::See(const ViewPose& pose) const {
  Scratch s;
  int64_t rays = 0;
  return impl_->See(pose, &s, &rays);
}

std::vector<Eigen::Vector3d> ViewVisibility::RayTargets(
    const ViewPose& pose) const {
  Scratch s;
  impl_->Candidates(pose, &s);
  return std::move(s.targets);
}

absl::StatusOr<std::vector<std::vector<Observation>>> ViewVisibility::SeeAll(
    std::span<const ViewPose> poses, const CancelToken& cancel,
    ProgressSink& progress, VisibilityStats* stats) const {
  const auto t0 = std::chrono::steady_clock::now();
  const size_t n = poses.size();
  std::vector<std::vector<Observation>> out(n);
  std::atomic<size_t> next{0};
  std::atomic<size_t> done{0};
  std::atomic<int64_t> rays{0};
  std::atomic<bool> stop{false};
  // Threads split by view (each view's rays stay one coherent batch);
  // results go to disjoint slots, so no locking.
  const auto work = [&](bool report) {
    Scratch s;
    int64_t my_rays = 0;
    size_t last = 0;
    while (!stop.load(std::memory_order_relaxed)) {
      if (cancel.IsCancelled()) {
        stop = true;
        break;
      }
      const size_t i = next.fetch_add(1);
      if (i >= n) break;
      int64_t r = 0;
      out[i] = impl_->See(poses[i], &s, &r);
      my_rays += r;
      const size_t d = done.fetch_add(1) + 1;
      // Only the calling thread reports (ProgressSink is single-threaded).
      if (report && d >= last + std::max<size_t>(1, n / 100)) {
        last = d;
        progress.Report("view_visibility", static_cast<double>(d) / n, "");
      }
    }
    rays += my_rays;
  };
  const size_t threads = std::min<size_t>(static_cast<size_t>(impl_->threads),
                                          std::max<size_t>(n, 1));
  std::vector<std::thread> pool;
  pool.reserve(threads - 1);
  for (size_t t = 1; t < threads; ++t) pool.emplace_back(work, false);
  work(true);
  for (auto& t : pool) t.join();
  if (cancel.IsCancelled()) return absl::CancelledError("cancelled");
  progress.Report("view_visibility", 1.0,
                  StrCat(n, " views, ", rays.load(), " occlusion rays"));
  if (stats != nullptr) {
    stats->views = static_cast<int64_t>(n);
    stats->rays = rays.load();
    stats->seconds =
        std::chrono::duration<double>(std::chrono::steady_clock::now() - t0)
            .count();
  }
  return out;
}

const ViewVisibilityParams& ViewVisibility::params() const {
  return impl_->params;
}
const viewpoints::CameraModel& ViewVisibility::camera() const {
  return impl_->camera;
}

}  // namespace vantage::visibility
