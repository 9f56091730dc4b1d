// Throughput of the 5-DOF view visibility (issue 9 stages 1 and 3; papers
// 003 sec. 2.3, 002 sec. 2.1) next to a raw Embree loop casting exactly the
// same rays on the same scene in the same run: the ratio is the figure
// (issue 9 acceptance, aim >= 0.7).
//
//   view_visibility_bench [--threads N] [--spacing M] [--triangles K,...]
//
// Scenes: the generated test buildings (L-shape, courtyard, overhang,
// tower + hall) side by side on a ground plate, split by max_edge until
// the mesh has about K triangles (default 10k, 100k, 1M). Samples:
// visibility::PoissonDiskSample at --spacing (default 0.5 m). Poses: rings
// of oblique views at ~30 m around each building (three heights, looking
// at its centre) and a nadir grid over the block.
//
// "ours" is ViewVisibility::SeeAll with N threads (hierarchy culling,
// range/facing/image tests, one coherent batch per view, sorting the
// result); "raw" casts the rays SeeAll cast (recorded through
// ViewVisibility::RayTargets) with nothing else in the loop: one
// rtcOccluded1 per ray, and one rtcOccluded1M stream per view, both split
// by view over N threads. Run the single-thread line under `taskset -c 1`;
// the machine is shared, so compare numbers of one run only.

#include <embree3/rtcore.h>
#include <sys/resource.h>
#include <time.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <string>
#include <thread>
#include <vector>

#include "bench/raw_embree.h"
#include "core/common/cancel.h"
#include "core/common/progress.h"
#include "core/viewpoints/camera.h"
#include "core/visibility/camera_frame.h"
#include "core/visibility/poisson_disk.h"
#include "core/visibility/ray_caster.h"
#include "core/visibility/view_visibility.h"
#include "tests/support/test_buildings.h"

namespace {

using Clock = std::chrono::steady_clock;
using vantage::geometry::TriangleMesh;
using vantage::visibility::ViewPose;

double Since(Clock::time_point t0) {
  return std::chrono::duration<double>(Clock::now() - t0).count();
}

double CpuSeconds() {  // all threads of the process
  timespec t{};
  clock_gettime(CLOCK_PROCESS_CPUTIME_ID, &t);
  return static_cast<double>(t.tv_sec) + 1e-9 * static_cast<double>(t.tv_nsec);
}

struct Stopwatch {
  Clock::time_point wall = Clock::now();
  double cpu = CpuSeconds();
};

struct Timing {  // best of the runs
  double wall = 1e30, cpu = 1e30;
  void Take(const Stopwatch& w) {
    wall = std::min(wall, Since(w.wall));
    cpu = std::min(cpu, CpuSeconds() - w.cpu);
  }
};

double PeakRssMb() {
  rusage u{};
  getrusage(RUSAGE_SELF, &u);
  return static_cast<double>(u.ru_maxrss) / 1024.0;
}

void Append(TriangleMesh* out, const TriangleMesh& m,
            const Eigen::Vector3d& offset) {
  const int base = static_cast<int>(out->vertices.size());
  for (const auto& v : m.vertices) out->vertices.push_back(v + offset);
  for (const auto& t : m.triangles)
    out->triangles.emplace_back(t + Eigen::Vector3i::Constant(base));
}

struct Building {
  Eigen::Vector3d centre;  // of its footprint, at the ground
  double height;
  double radius;  // of its footprint's bounding circle
};

// The four test buildings on a 130 x 130 m ground plate.
TriangleMesh Block(double max_edge, std::vector<Building>* buildings) {
  namespace t = vantage::testing;
  TriangleMesh m;
  Append(&m, t::LShapedBuilding(max_edge), {0, 0, 0});
  Append(&m, t::CourtyardBuilding(max_edge), {55, 0, 0});
  Append(&m, t::OverhangBuilding(max_edge), {0, 50, 0});
  Append(&m, t::TowerAndHall(max_edge), {45, 55, 0});
  t::AddGround(&m, 58, 37, 65, max_edge);
  if (buildings != nullptr) {
    *buildings = {{{20, 15, 0}, 15, 25},
                  {{75, 20, 0}, 14, 28},
                  {{15, 65, 0}, 14, 21},
                  {{51, 61, 0}, 60, 9},
                  {{92, 61, 0}, 8, 28}};
  }
  return m;
}

// max_edge giving about `target` triangles (the count goes as 1/edge^2).
double EdgeFor(size_t target) {
  double e = 4.0;
  for (int it = 0; it < 4; ++it) {
    const size_t n = Block(e, nullptr).triangles.size();
    e *= std::sqrt(static_cast<double>(n) / static_cast<double>(target));
  }
  return e;
}

std::vector<ViewPose> Poses(const std::vector<Building>& buildings) {
  std::vector<ViewPose> out;
  for (const Building& b : buildings) {
    const double r = b.radius + 30;  // ~30 m off the facade
    for (const double frac : {0.3, 0.7, 1.2}) {
      const int n = 40;
      for (int k = 0; k < n; ++k) {
        const double a = 2 * M_PI * k / n;
        ViewPose p;
        p.position =
            b.centre + Eigen::Vector3d(r * std::cos(a), r * std::sin(a),
                                       std::max(5.0, frac * b.height + 5));
        const Eigen::Vector3d look =
            b.centre + Eigen::Vector3d(0, 0, 0.5 * b.height);
        vantage::visibility::HeadingPitchOf(look - p.position, &p.heading_rad,
                                            &p.pitch_rad);
        out.push_back(p);
      }
    }
  }
  // Nadir grid 30 m over the taller neighbours' roofs.
  for (double y = -20; y <= 95; y += 10) {
    for (double x = -5; x <= 120; x += 10) {
      ViewPose p;
      p.position = {x, y, 45};
      p.heading_rad = 0;
      p.pitch_rad = -M_PI / 2;
      out.push_back(p);
    }
  }
  return out;
}

using vantage::bench::BuildRaw;
using vantage::bench::FillRay;
using vantage::bench::RawScene;

// Runs body(view) for every view over `threads` threads pulling views from
// a counter (the split SeeAll uses).
template <typename Body>
void ForViews(size_t views, int threads, Body body) {
  std::atomic<size_t> next{0};
  const auto work = [&] {
    for (size_t i = next.fetch_add(1); i < views; i = next.fetch_add(1))
      body(i);
  };
  std::vector<std::thread> pool;
  for (int t = 1; t < threads; ++t) pool.emplace_back(work);
  work();
  for (auto& t : pool) t.join();
}

void RunScene(size_t target, double spacing, int threads) {
  const double edge = EdgeFor(target);
  std::vector<Building> buildings;
  const TriangleMesh mesh = Block(edge, &buildings);
  vantage::NullProgressSink progress;

  auto t0 = Clock::now();
  vantage::visibility::PoissonDiskParams pp;
  pp.spacing_m = spacing;
  auto samples = vantage::visibility::PoissonDiskSample(
      mesh, pp, vantage::NeverCancelled(), progress);
  const double t_sample = Since(t0);
  if (!samples.ok()) {
    std::fprintf(stderr, "%s\n", samples.status().ToString().c_str());
    std::exit(1);
  }
  t0 = Clock::now();
  auto caster = vantage::visibility::RayCaster::Create(mesh);
  const double t_bvh = Since(t0);
  if (!caster.ok()) std::exit(1);
  const vantage::viewpoints::CameraModel cam;
  vantage::visibility::ViewVisibilityParams vp;
  vp.threads = threads;
  t0 = Clock::now();
  auto vis =
      vantage::visibility::ViewVisibility::Create(**caster, *samples, cam, vp);
  const double t_index = Since(t0);
  if (!vis.ok()) std::exit(1);
  const std::vector<ViewPose> poses = Poses(buildings);

  // The exact rays SeeAll casts, per view, in its order.
  std::vector<std::vector<Eigen::Vector3d>> rays(poses.size());
  int64_t n_rays = 0;
  for (size_t k = 0; k < poses.size(); ++k) {
    rays[k] = (*vis)->RayTargets(poses[k]);
    n_rays += static_cast<int64_t>(rays[k].size());
  }
  RawScene raw;
  BuildRaw(mesh, &raw);
  const double eps = vp.ray_eps_m;

  // Best of three, the three loops interleaved so that a load change on
  // the shared machine hits them alike; wall and process CPU time (the
  // CPU ratio is what a neighbour's load distorts least).
  Timing ours, raw1, rawm;
  int64_t ours_rays = 0;
  std::vector<int64_t> blocked(poses.size(), 0);
  for (int rep = 0; rep < 3; ++rep) {
    Stopwatch w;
    vantage::visibility::VisibilityStats stats;
    auto r = (*vis)->SeeAll(poses, vantage::NeverCancelled(), progress, &stats);
    if (!r.ok()) std::exit(1);
    ours.Take(w);
    ours_rays = stats.rays;
    r = std::vector<std::vector<vantage::visibility::Observation>>();

    w = Stopwatch();
    ForViews(poses.size(), threads, [&](size_t k) {
      RTCIntersectContext ctx;
      rtcInitIntersectContext(&ctx);
      int64_t hits = 0;
      for (const auto& target : rays[k]) {
        RTCRay ray;
        FillRay(raw, poses[k].position, target, eps, &ray);
        rtcOccluded1(raw.scene, &ctx, &ray);
        hits += ray.tfar < 0;
      }
      blocked[k] = hits;
    });
    raw1.Take(w);

    w = Stopwatch();
    ForViews(poses.size(), threads, [&](size_t k) {
      RTCIntersectContext ctx;
      rtcInitIntersectContext(&ctx);
      ctx.flags = RTC_INTERSECT_CONTEXT_FLAG_COHERENT;
      thread_local std::vector<RTCRay> batch;
      batch.resize(rays[k].size());
      for (size_t i = 0; i < rays[k].size(); ++i)
        FillRay(raw, poses[k].position, rays[k][i], eps, &batch[i]);
      rtcOccluded1M(raw.scene, &ctx, batch.data(),
                    static_cast<unsigned>(batch.size()), sizeof(RTCRay));
    });
    rawm.Take(w);
  }
  int64_t n_blocked = 0;
  for (const int64_t b : blocked) n_blocked += b;
  const double n = static_cast<double>(n_rays);
  std::printf(
      "| %zu | %zu | %zu | %lld%s | %.1f | %.2f | %.2f | %.3f | %.3f | %.2f "
      "| %.3f | %.3f | %.2f | %.2f | %.2f | %.2f | %.0f |\n",
      mesh.triangles.size(), samples->size(), poses.size(),
      static_cast<long long>(n_rays), ours_rays == n_rays ? "" : " (!)",
      100.0 * static_cast<double>(n_blocked) / n, t_sample, t_bvh, t_index,
      ours.wall, n / ours.wall / 1e6, raw1.wall, rawm.wall,
      raw1.wall / ours.wall, rawm.wall / ours.wall, raw1.cpu / ours.cpu,
      rawm.cpu / ours.cpu, PeakRssMb());
  std::fflush(stdout);
}

}  // namespace

int main(int argc, char** argv) {
  int threads = 1;
  double spacing = 0.5;
  std::vector<size_t> targets = {10'000, 100'000, 1'000'000};
  for (int i = 1; i + 1 < argc; i += 2) {
    const std::string a = argv[i];
    if (a == "--threads") threads = std::max(1, std::atoi(argv[i + 1]));
    if (a == "--spacing") spacing = std::atof(argv[i + 1]);
    if (a == "--triangles") {
      targets.clear();
      std::string s = argv[i + 1];
      for (size_t p = 0; p < s.size();) {
        const size_t q = std::min(s.find(',', p), s.size());
        targets.push_back(
            static_cast<size_t>(std::atof(s.substr(p, q - p).c_str())));
        p = q + 1;
      }
    }
  }
  std::printf(
      "view visibility, %d thread(s), Poisson-disk spacing %.2f m (ours = "
      "ViewVisibility::SeeAll incl. culling and tests; raw = the same rays, "
      "nothing else; best of 3)\n\n",
      threads, spacing);
  std::printf(
      "| triangles | samples | views | rays | blocked %% | sampling s | BVH s "
      "| index s | ours s | ours Mrays/s | raw 1 s | raw 1M s | ours/raw 1 "
      "| ours/raw 1M | ours/raw 1 (CPU) | ours/raw 1M (CPU) | peak RSS MB "
      "|\n|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|"
      "---|\n");
  for (const size_t t : targets) RunScene(t, spacing, threads);
  return 0;
}
