// Rays/s of the visibility test (paper 000 sec. 2.3, eq. 2) next to a raw
// Embree loop casting the same rays on the same scene, in one run: the
// ratio is the figure (docs/repair.md).
//
//   visibility_bench [--obj FILE] [--height M] [--spacing M] [--density D]
//
// Scene: the Delft LoD1 test area as a triangle mesh (28,619 triangles),
// surface samples on it, a nadir grid of viewpoints over it. "Ours" is
// visibility::EvaluateVisibility (frustum, angle and occlusion tests, rays
// per viewpoint cast together); "raw" casts exactly the occlusion rays it
// cast, one rtcOccluded1 call per ray in the same order, with nothing else
// in the loop (a second raw run casts each viewpoint's rays as one
// rtcOccluded1M stream).

#include <embree3/rtcore.h>

#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <random>
#include <string>
#include <vector>

#include "bench/raw_embree.h"
#include "core/common/cancel.h"
#include "core/io/obj_reader.h"
#include "core/viewpoints/camera.h"
#include "core/visibility/ray_caster.h"
#include "core/visibility/surface_samples.h"
#include "core/visibility/visibility_rate.h"

namespace {

using Clock = std::chrono::steady_clock;
using vantage::viewpoints::Viewpoint;

double Since(Clock::time_point t0) {
  return std::chrono::duration<double>(Clock::now() - t0).count();
}

using vantage::bench::BuildRaw;
using vantage::bench::FillRay;
using vantage::bench::RawScene;

}  // namespace

int main(int argc, char** argv) {
  std::string obj =
      std::string(VANTAGE_SHARED_DATA) + "/ahn3-delft/testarea_lod1.obj";
  double height = 60, spacing = 15, density = 4;
  for (int i = 1; i + 1 < argc; i += 2) {
    const std::string a = argv[i];
    if (a == "--obj") obj = argv[i + 1];
    if (a == "--height") height = std::atof(argv[i + 1]);
    if (a == "--spacing") spacing = std::atof(argv[i + 1]);
    if (a == "--density") density = std::atof(argv[i + 1]);
  }
  auto m = vantage::io::ReadObjFile(obj);
  if (!m.ok()) {
    std::fprintf(stderr, "%s\n", m.status().ToString().c_str());
    return 1;
  }
  const auto& mesh = m->mesh;
  std::mt19937_64 rng(1);
  const auto samples =
      vantage::visibility::SampleSurface(mesh, {}, density, rng);
  Eigen::Vector3d lo = mesh.vertices[0], hi = lo;
  for (const auto& v : mesh.vertices) {
    lo = lo.cwiseMin(v);
    hi = hi.cwiseMax(v);
  }
  std::vector<Viewpoint> vps;
  for (double y = lo.y(); y <= hi.y(); y += spacing) {
    for (double x = lo.x(); x <= hi.x(); x += spacing) {
      Viewpoint v;
      v.position = {x, y, hi.z() + height};
      vps.push_back(v);
    }
  }
  const vantage::viewpoints::CameraModel cam;
  const vantage::visibility::VisibilityParams params;
  auto caster = vantage::visibility::RayCaster::Create(mesh);
  if (!caster.ok()) return 1;

  // The exact rays EvaluateVisibility casts (same candidate rules).
  std::vector<std::pair<size_t, Eigen::Vector3d>> rays;  // viewpoint, target
  const double cos_max = std::cos(params.max_observation_angle_rad);
  for (size_t k = 0; k < vps.size(); ++k) {
    for (const auto& sp : samples) {
      if (sp.normal.z() < params.min_normal_z) continue;
      if (!vantage::visibility::InNadirFrustum(vps[k], cam, sp.position))
        continue;
      if ((vps[k].position - sp.position).normalized().dot(sp.normal) < cos_max)
        continue;
      rays.emplace_back(k, sp.position + params.surface_offset_m * sp.normal);
    }
  }

  double ours = 1e30;
  int64_t ours_rays = 0;
  for (int rep = 0; rep < 3; ++rep) {  // best of three
    const auto t0 = Clock::now();
    auto r = vantage::visibility::EvaluateVisibility(
        **caster, samples, vps, cam, params, vantage::NeverCancelled());
    ours = std::min(ours, Since(t0));
    if (!r.ok()) return 1;
    ours_rays = r->rays;
  }

  RawScene raw;
  BuildRaw(mesh, &raw);
  double raw1 = 1e30, rawm = 1e30;
  int64_t hits = 0;
  for (int rep = 0; rep < 3; ++rep) {
    RTCIntersectContext ctx;
    rtcInitIntersectContext(&ctx);
    hits = 0;
    auto t0 = Clock::now();
    for (const auto& [k, target] : rays) {
      RTCRay r;
      FillRay(raw, vps[k].position, target, 1e-3, &r);
      rtcOccluded1(raw.scene, &ctx, &r);
      hits += r.tfar < 0;
    }
    raw1 = std::min(raw1, Since(t0));
    // Each viewpoint's rays as one coherent stream.
    ctx.flags = RTC_INTERSECT_CONTEXT_FLAG_COHERENT;
    std::vector<RTCRay> batch;
    t0 = Clock::now();
    for (size_t i = 0; i < rays.size();) {
      size_t j = i;
      batch.clear();
      while (j < rays.size() && rays[j].first == rays[i].first) {
        batch.emplace_back();
        FillRay(raw, vps[rays[j].first].position, rays[j].second, 1e-3,
                &batch.back());
        ++j;
      }
      rtcOccluded1M(raw.scene, &ctx, batch.data(),
                    static_cast<unsigned>(batch.size()), sizeof(RTCRay));
      i = j;
    }
    rawm = std::min(rawm, Since(t0));
  }
  const double n = static_cast<double>(rays.size());
  std::printf(
      "visibility on %s: %zu triangles, %zu samples, %zu viewpoints, %zu "
      "occlusion rays (EvaluateVisibility counted %lld), %.1f %% blocked\n",
      obj.c_str(), mesh.triangles.size(), samples.size(), vps.size(),
      rays.size(), static_cast<long long>(ours_rays),
      100.0 * static_cast<double>(hits) / n);
  std::printf("  ours (frustum + angle + occlusion): %.3f s, %.2f Mrays/s\n",
              ours, n / ours / 1e6);
  std::printf("  raw rtcOccluded1 loop (rays only):  %.3f s, %.2f Mrays/s\n",
              raw1, n / raw1 / 1e6);
  std::printf("  raw rtcOccluded1M per viewpoint:    %.3f s, %.2f Mrays/s\n",
              rawm, n / rawm / 1e6);
  std::printf("  ratio ours / raw loop = %.2f, ours / raw stream = %.2f\n",
              raw1 / ours, rawm / ours);
  return 0;
}
