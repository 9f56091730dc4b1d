#include "core/visibility/ray_caster.h"

#include <embree3/rtcore.h>

#include <cmath>
#include <limits>
#include <mutex>
#include <string>

#include "core/common/strings.h"

namespace vantage::visibility {

namespace {

// Embree reports errors through a C callback; remember the first one.
struct ErrorSink {
  std::mutex mu;
  std::string first;
};

void OnEmbreeError(void* user, RTCError code, const char* msg) {
  auto* sink = static_cast<ErrorSink*>(user);
  std::lock_guard<std::mutex> lock(sink->mu);
  if (sink->first.empty())
    sink->first =
        StrCat("embree error ", static_cast<int>(code), ": ", msg ? msg : "");
}

}  // namespace

struct RayCaster::Impl {
  ErrorSink errors;
  RTCDevice device = nullptr;
  RTCScene scene = nullptr;
  Eigen::Vector3d origin = Eigen::Vector3d::Zero();
  size_t triangles = 0;
  // The shifted single-precision vertex and index buffers Embree built its
  // BVH from (owned by the geometry, which the committed scene retains), so
  // the point-query callback measures the very triangles Embree culls.
  const float* vertices = nullptr;
  const unsigned* indices = nullptr;

  ~Impl() {
    if (scene) rtcReleaseScene(scene);
    if (device) rtcReleaseDevice(device);
  }

  void FillRay(const Eigen::Vector3d& from, const Eigen::Vector3d& to,
               double eps, RTCRay* r) const {
    const Eigen::Vector3d a = from - origin;
    const Eigen::Vector3d d = to - from;
    const double len = d.norm();
    r->org_x = static_cast<float>(a.x());
    r->org_y = static_cast<float>(a.y());
    r->org_z = static_cast<float>(a.z());
    r->dir_x = static_cast<float>(d.x() / len);
    r->dir_y = static_cast<float>(d.y() / len);
    r->dir_z = static_cast<float>(d.z() / len);
    r->tnear = static_cast<float>(eps);
    r->tfar = static_cast<float>(std::max(0.0, len - eps));
    r->time = 0;
    r->mask = 0xFFFFFFFFu;
    r->id = 0;
    r->flags = 0;
  }
};

RayCaster::RayCaster(std::unique_ptr<Impl> impl) : impl_(std::move(impl)) {}
RayCaster::~RayCaster() = default;

absl::StatusOr<std::unique_ptr<RayCaster>> RayCaster::Create(
    const geometry::TriangleMesh& mesh) {
  if (mesh.triangles.empty())
    return absl::InvalidArgumentError("ray caster needs at least one triangle");
  const int nv = static_cast<int>(mesh.vertices.size());
  Eigen::Vector3d lo = mesh.vertices[0], hi = mesh.vertices[0];
  for (const auto& v : mesh.vertices) {
    if (!v.allFinite())
      return absl::InvalidArgumentError("mesh has a non-finite vertex");
    lo = lo.cwiseMin(v);
    hi = hi.cwiseMax(v);
  }
  for (const auto& t : mesh.triangles) {
    for (int k = 0; k < 3; ++k) {
      if (t[k] < 0 || t[k] >= nv)
        return absl::InvalidArgumentError(
            "mesh has a triangle index out of range");
    }
  }
  auto impl = std::make_unique<Impl>();
  impl->origin = 0.5 * (lo + hi);
  impl->device = rtcNewDevice("threads=1");
  if (impl->device == nullptr)
    return absl::InternalError("rtcNewDevice failed");
  rtcSetDeviceErrorFunction(impl->device, OnEmbreeError, &impl->errors);
  impl->scene = rtcNewScene(impl->device);
  rtcSetSceneBuildQuality(impl->scene, RTC_BUILD_QUALITY_HIGH);
  RTCGeometry geom = rtcNewGeometry(impl->device, RTC_GEOMETRY_TYPE_TRIANGLE);
  auto* v = static_cast<float*>(rtcSetNewGeometryBuffer(
      geom, RTC_BUFFER_TYPE_VERTEX, 0, RTC_FORMAT_FLOAT3, 3 * sizeof(float),
      mesh.vertices.size()));
  auto* idx = static_cast<unsigned*>(
      rtcSetNewGeometryBuffer(geom, RTC_BUFFER_TYPE_INDEX, 0, RTC_FORMAT_UINT3,
                              3 * sizeof(unsigned), mesh.triangles.size()));
  if (v == nullptr || idx == nullptr) {
    rtcReleaseGeometry(geom);
    return absl::InternalError(StrCat("embree buffers: ", impl->errors.first));
  }
  for (size_t i = 0; i < mesh.vertices.size(); ++i) {
    const Eigen::Vector3d p = mesh.vertices[i] - impl->origin;
    v[3 * i] = static_cast<float>(p.x());
    v[3 * i + 1] = static_cast<float>(p.y());
    v[3 * i + 2] = static_cast<float>(p.z());
  }
  for (size_t i = 0; i < mesh.triangles.size(); ++i) {
    for (int k = 0; k < 3; ++k)
      idx[3 * i + static_cast<size_t>(k)] =
          static_cast<unsigned>(mesh.triangles[i][k]);
  }
  impl->vertices = v;
  impl->indices = idx;
  rtcCommitGeometry(geom);
  rtcAttachGeometry(impl->scene, geom);
  rtcReleaseGeometry(geom);
  rtcCommitScene(impl->scene);
  if (rtcGetDeviceError(impl->device) != RTC_ERROR_NONE ||
      !impl->errors.first.empty()) {
    return absl::InternalError(
        StrCat("building the embree scene failed: ", impl->errors.first));
  }
  impl->triangles = mesh.triangles.size();
  return std::unique_ptr<RayCaster>(new RayCaster(std::move(impl)));
}

bool RayCaster::Clear(const Eigen::Vector3d& from, const Eigen::Vector3d& to,
                      double eps) const {
  // Embree asserts on invalid rays; a non-finite segment is never clear.
  if (!from.allFinite() || !to.allFinite()) return false;
  if ((to - from).norm() <= 2 * eps) return true;
  RTCIntersectContext ctx;
  rtcInitIntersectContext(&ctx);
  RTCRay ray;
  impl_->FillRay(from, to, eps, &ray);
  rtcOccluded1(impl_->scene, &ctx, &ray);
  return ray.tfar >= 0;  // Embree sets tfar = -inf on a hit
}

void RayCaster::ClearBatch(const Eigen::Vector3d& from,
                           std::span<const Eigen::Vector3d> targets,
                           std::vector<uint8_t>* visible, double eps) const {
  visible->assign(targets.size(), 1);
  constexpr size_t kChunk = 256;
  std::vector<RTCRay> rays(kChunk);
  RTCIntersectContext ctx;
  rtcInitIntersectContext(&ctx);
  ctx.flags = RTC_INTERSECT_CONTEXT_FLAG_COHERENT;
  for (size_t start = 0; start < targets.size(); start += kChunk) {
    const size_t n = std::min(kChunk, targets.size() - start);
    for (size_t i = 0; i < n; ++i) {
      const Eigen::Vector3d& t = targets[start + i];
      // Degenerate or non-finite rays: a harmless dummy, result fixed below.
      impl_->FillRay(from,
                     t.allFinite() && (t - from).norm() > 2 * eps
                         ? t
                         : from + Eigen::Vector3d::UnitZ(),
                     eps, &rays[i]);
    }
    rtcOccluded1M(impl_->scene, &ctx, rays.data(), static_cast<unsigned>(n),
                  sizeof(RTCRay));
    for (size_t i = 0; i < n; ++i) {
      const Eigen::Vector3d& t = targets[start + i];
      if (!t.allFinite() || !from.allFinite()) {
        (*visible)[start + i] = 0;
      } else if ((t - from).norm() > 2 * eps) {
        (*visible)[start + i] = rays[i].tfar >= 0 ? 1 : 0;
      }
    }
  }
}

std::optional<RayCaster::Hit> RayCaster::FirstHit(
    const Eigen::Vector3d& origin, const Eigen::Vector3d& direction,
    double max_distance) const {
  const double len = direction.norm();
  if (!origin.allFinite() || !direction.allFinite() || !(len > 0) ||
      !(max_distance > 0) || !std::isfinite(max_distance)) {
    return std::nullopt;
  }
  const Eigen::Vector3d d = direction / len;
  RTCIntersectContext ctx;
  rtcInitIntersectContext(&ctx);
  RTCRayHit rh;
  impl_->FillRay(origin, origin + d * max_distance, 0.0, &rh.ray);
  rh.ray.tnear = 0.0f;
  rh.ray.tfar = static_cast<float>(max_distance);
  rh.hit.geomID = RTC_INVALID_GEOMETRY_ID;
  rh.hit.instID[0] = RTC_INVALID_GEOMETRY_ID;
  rtcIntersect1(impl_->scene, &ctx, &rh);
  if (rh.hit.geomID == RTC_INVALID_GEOMETRY_ID) return std::nullopt;
  Hit hit;
  hit.distance = rh.ray.tfar;
  hit.point = origin + d * hit.distance;
  Eigen::Vector3d n(rh.hit.Ng_x, rh.hit.Ng_y, rh.hit.Ng_z);
  if (n.norm() > 0) n.normalize();
  if (n.dot(d) > 0) n = -n;  // face the origin
  hit.normal = n;
  return hit;
}

namespace {

// Closest point to `p` on triangle abc (Ericson, Real-Time Collision
// Detection, 2005, sec. 5.1.5): classify p against the Voronoi regions of
// the vertices, then the edges, else it projects inside the face. Exact in
// doubles for any triangle, degenerate ones included (they fall into a
// vertex or edge region).
Eigen::Vector3d ClosestPointOnTriangle(const Eigen::Vector3d& p,
                                       const Eigen::Vector3d& a,
                                       const Eigen::Vector3d& b,
                                       const Eigen::Vector3d& c) {
  const Eigen::Vector3d ab = b - a, ac = c - a, ap = p - a;
  const double d1 = ab.dot(ap), d2 = ac.dot(ap);
  if (d1 <= 0 && d2 <= 0) return a;
  const Eigen::Vector3d bp = p - b;
  const double d3 = ab.dot(bp), d4 = ac.dot(bp);
  if (d3 >= 0 && d4 <= d3) return b;
  const double vc = d1 * d4 - d3 * d2;
  if (vc <= 0 && d1 >= 0 && d3 <= 0) return a + (d1 / (d1 - d3)) * ab;
  const Eigen::Vector3d cp = p - c;
  const double d5 = ab.dot(cp), d6 = ac.dot(cp);
  if (d6 >= 0 && d5 <= d6) return c;
  const double vb = d5 * d2 - d1 * d6;
  if (vb <= 0 && d2 >= 0 && d6 <= 0) return a + (d2 / (d2 - d6)) * ac;
  const double va = d3 * d6 - d5 * d4;
  if (va <= 0 && (d4 - d3) >= 0 && (d5 - d6) >= 0)
    return b + ((d4 - d3) / ((d4 - d3) + (d5 - d6))) * (c - b);
  const double denom = va + vb + vc;
  if (!(denom > 0)) return a;  // degenerate: every region test failed
  return a + ab * (vb / denom) + ac * (vc / denom);
}

// State of one DistanceToSurface call, handed to Embree's callback.
struct PointQueryState {
  const float* vertices;
  const unsigned* indices;
  Eigen::Vector3d point;  // shifted frame, doubles
  double best_sq;         // squared distance of the closest triangle so far
};

Eigen::Vector3d VertexAt(const float* v, unsigned i) {
  return {v[3 * static_cast<size_t>(i)], v[3 * static_cast<size_t>(i) + 1],
          v[3 * static_cast<size_t>(i) + 2]};
}

// Called by rtcPointQuery for every triangle whose bounds intersect the
// query sphere; shrinking the radius lets Embree cull the rest of the BVH.
// Returns true when the radius changed (Embree's contract).
bool PointQueryTriangle(RTCPointQueryFunctionArguments* args) {
  auto* st = static_cast<PointQueryState*>(args->userPtr);
  const unsigned* f = st->indices + 3 * static_cast<size_t>(args->primID);
  const Eigen::Vector3d q = ClosestPointOnTriangle(
      st->point, VertexAt(st->vertices, f[0]), VertexAt(st->vertices, f[1]),
      VertexAt(st->vertices, f[2]));
  const double d_sq = (q - st->point).squaredNorm();
  if (d_sq >= st->best_sq) return false;
  st->best_sq = d_sq;
  const float r = static_cast<float>(std::sqrt(d_sq));
  // Never shrink below the true distance through float rounding: a
  // triangle at exactly the same distance may still come.
  const float r_up = std::nextafter(r, std::numeric_limits<float>::max());
  if (r_up < args->query->radius) {
    args->query->radius = r_up;
    return true;
  }
  return false;
}

}  // namespace

std::optional<double> RayCaster::DistanceToSurface(const Eigen::Vector3d& point,
                                                   double max_distance) const {
  if (!point.allFinite() || std::isnan(max_distance) || max_distance < 0)
    return std::nullopt;
  const Eigen::Vector3d p = point - impl_->origin;
  RTCPointQuery query;
  query.x = static_cast<float>(p.x());
  query.y = static_cast<float>(p.y());
  query.z = static_cast<float>(p.z());
  query.time = 0;
  // Embree compares the radius with float bounds: widen it by one ulp and
  // a relative margin so a triangle at exactly max_distance is not culled
  // by the rounding of the query point; the exact test is below, in doubles.
  const float radius = static_cast<float>(max_distance);
  query.radius = std::isfinite(radius)
                     ? std::nextafter(radius * 1.0001f + 1e-4f,
                                      std::numeric_limits<float>::infinity())
                     : std::numeric_limits<float>::infinity();
  PointQueryState st{impl_->vertices, impl_->indices, p,
                     std::numeric_limits<double>::infinity()};
  RTCPointQueryContext ctx;
  rtcInitPointQueryContext(&ctx);
  rtcPointQuery(impl_->scene, &query, &ctx, PointQueryTriangle, &st);
  if (!std::isfinite(st.best_sq)) return std::nullopt;
  const double d = std::sqrt(st.best_sq);
  if (d > max_distance) return std::nullopt;
  return d;
}

bool RayCaster::IsInside(const Eigen::Vector3d& point) const {
  if (!point.allFinite()) return false;
  const Eigen::Vector3d p = point - impl_->origin;
  int back = 0;
  for (int axis = 0; axis < 3; ++axis) {
    for (const float sign : {1.0f, -1.0f}) {
      RTCIntersectContext ctx;
      rtcInitIntersectContext(&ctx);
      RTCRayHit rh;
      rh.ray.org_x = static_cast<float>(p.x());
      rh.ray.org_y = static_cast<float>(p.y());
      rh.ray.org_z = static_cast<float>(p.z());
      rh.ray.dir_x = axis == 0 ? sign : 0.0f;
      rh.ray.dir_y = axis == 1 ? sign : 0.0f;
      rh.ray.dir_z = axis == 2 ? sign : 0.0f;
      rh.ray.tnear = 0.0f;
      rh.ray.tfar = std::numeric_limits<float>::infinity();
      rh.ray.time = 0;
      rh.ray.mask = 0xFFFFFFFFu;
      rh.ray.id = 0;
      rh.ray.flags = 0;
      rh.hit.geomID = RTC_INVALID_GEOMETRY_ID;
      rh.hit.instID[0] = RTC_INVALID_GEOMETRY_ID;
      rtcIntersect1(impl_->scene, &ctx, &rh);
      if (rh.hit.geomID == RTC_INVALID_GEOMETRY_ID) continue;
      // The winding normal from our own buffers (not Embree's Ng, whose
      // sign convention is Embree's), the component along the ray.
      const unsigned* f =
          impl_->indices + 3 * static_cast<size_t>(rh.hit.primID);
      const Eigen::Vector3d a = VertexAt(impl_->vertices, f[0]);
      const Eigen::Vector3d n = (VertexAt(impl_->vertices, f[1]) - a)
                                    .cross(VertexAt(impl_->vertices, f[2]) - a);
      back += n[axis] * sign > 0;
    }
  }
  return back >= 4;
}

size_t RayCaster::triangle_count() const { return impl_->triangles; }

}  // namespace vantage::visibility
