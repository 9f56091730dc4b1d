#pragma once

// The "raw Embree loop" the visibility benches compare with: a scene built
// with the same settings as visibility::RayCaster (one build thread, high
// quality BVH, coordinates shifted to the mesh centre) and rays filled
// exactly as it casts them, with nothing else around the Embree calls.

#include <embree3/rtcore.h>

#include <Eigen/Core>

#include "core/geometry/mesh.h"

namespace vantage::bench {

struct RawScene {
  RTCDevice device = nullptr;
  RTCScene scene = nullptr;
  Eigen::Vector3d origin;
  ~RawScene() {
    if (scene) rtcReleaseScene(scene);
    if (device) rtcReleaseDevice(device);
  }
};

inline void BuildRaw(const geometry::TriangleMesh& mesh, RawScene* raw) {
  Eigen::Vector3d lo = mesh.vertices[0], hi = lo;
  for (const auto& v : mesh.vertices) {
    lo = lo.cwiseMin(v);
    hi = hi.cwiseMax(v);
  }
  raw->origin = 0.5 * (lo + hi);
  raw->device = rtcNewDevice("threads=1");
  raw->scene = rtcNewScene(raw->device);
  rtcSetSceneBuildQuality(raw->scene, RTC_BUILD_QUALITY_HIGH);
  RTCGeometry g = rtcNewGeometry(raw->device, RTC_GEOMETRY_TYPE_TRIANGLE);
  auto* v = static_cast<float*>(
      rtcSetNewGeometryBuffer(g, RTC_BUFFER_TYPE_VERTEX, 0, RTC_FORMAT_FLOAT3,
                              3 * sizeof(float), mesh.vertices.size()));
  auto* idx = static_cast<unsigned*>(
      rtcSetNewGeometryBuffer(g, RTC_BUFFER_TYPE_INDEX, 0, RTC_FORMAT_UINT3,
                              3 * sizeof(unsigned), mesh.triangles.size()));
  for (size_t i = 0; i < mesh.vertices.size(); ++i) {
    const Eigen::Vector3d p = mesh.vertices[i] - raw->origin;
    for (int k = 0; k < 3; ++k) v[3 * i + k] = static_cast<float>(p[k]);
  }
  for (size_t i = 0; i < mesh.triangles.size(); ++i) {
    for (int k = 0; k < 3; ++k)
      idx[3 * i + k] = static_cast<unsigned>(mesh.triangles[i][k]);
  }
  rtcCommitGeometry(g);
  rtcAttachGeometry(raw->scene, g);
  rtcReleaseGeometry(g);
  rtcCommitScene(raw->scene);
}

// The segment from-to, its ends shortened by eps (RayCaster::Clear's).
inline void FillRay(const RawScene& raw, const Eigen::Vector3d& from,
                    const Eigen::Vector3d& to, double eps, RTCRay* r) {
  const Eigen::Vector3d o = from - raw.origin;
  const Eigen::Vector3d d = to - from;
  const double len = d.norm();
  r->org_x = static_cast<float>(o.x());
  r->org_y = static_cast<float>(o.y());
  r->org_z = static_cast<float>(o.z());
  r->dir_x = static_cast<float>(d.x() / len);
  r->dir_y = static_cast<float>(d.y() / len);
  r->dir_z = static_cast<float>(d.z() / len);
  r->tnear = static_cast<float>(eps);
  r->tfar = static_cast<float>(len - eps);
  r->time = 0;
  r->mask = 0xFFFFFFFF;
  r->id = 0;
  r->flags = 0;
}

}  // namespace vantage::bench
