#pragma once

#include <Eigen/Core>
#include <memory>
#include <optional>
#include <span>
#include <vector>

#include "absl/status/statusor.h"
#include "core/geometry/mesh.h"

namespace vantage::visibility {

// Occlusion queries against a static triangle mesh with Embree 3 (the
// pattern of Open3D's RaycastingScene: a pimpl over the device and scene).
//
// Coordinates are in the mesh's scene CRS, metres; internally they are
// shifted to the mesh's centre before Embree's single-precision floats, so
// projected coordinates of ~10^5..10^6 m keep millimetre precision.
//
// Thread safety: const methods may be called concurrently (Embree scenes
// are read-only after commit).
class RayCaster {
 public:
  // InvalidArgument for an empty mesh, bad indices or non-finite vertices;
  // Internal if Embree reports an error (recorded from its error callback,
  // never thrown).
  static absl::StatusOr<std::unique_ptr<RayCaster>> Create(
      const geometry::TriangleMesh& mesh);
  ~RayCaster();
  RayCaster(const RayCaster&) = delete;
  RayCaster& operator=(const RayCaster&) = delete;

  // True if the open segment from `from` to `to` hits no triangle (ends
  // shortened by `eps` metres so that a point on the surface can see).
  bool Clear(const Eigen::Vector3d& from, const Eigen::Vector3d& to,
             double eps = 1e-3) const;

  // Clear() for one origin and many targets, cast together (coherent rays:
  // callers should pass targets in spatial order). visible[i] = 1 if clear.
  void ClearBatch(const Eigen::Vector3d& from,
                  std::span<const Eigen::Vector3d> targets,
                  std::vector<uint8_t>* visible, double eps = 1e-3) const;

  struct Hit {
    double distance = 0;                              // along the ray, metres
    Eigen::Vector3d point = Eigen::Vector3d::Zero();  // scene CRS
    Eigen::Vector3d normal =
        Eigen::Vector3d::UnitZ();  // unit, facing the ray's origin
  };
  // The first triangle hit by the ray from `origin` along `direction`
  // (normalised here) within `max_distance`, or nullopt.
  std::optional<Hit> FirstHit(const Eigen::Vector3d& origin,
                              const Eigen::Vector3d& direction,
                              double max_distance) const;

  // Distance from `point` to the nearest point of the mesh when it is at
  // most `max_distance` (Embree's rtcPointQuery with a point-triangle
  // distance callback), else nullopt. For the clearance constraint.
  // Unsigned: a point inside a closed mesh gets its distance to the nearest
  // face. Computed in doubles against the single-precision vertices Embree
  // holds (shifted to the mesh centre: error ~1e-7 x the mesh's extent).
  // `max_distance` may be +inf (the nearest distance, always found);
  // nullopt for a non-finite point or a negative or NaN max_distance.
  // Cost O(log n) per query for a point near the surface, growing with the
  // number of triangles within max_distance.
  std::optional<double> DistanceToSurface(const Eigen::Vector3d& point,
                                          double max_distance) const;

  // True when `point` lies inside the model, taken as closed and wound
  // outward (mesh.h): at least 4 of the 6 axis-aligned rays from it first
  // hit a triangle from behind (its normal along the ray). The vote
  // tolerates an open floor or a few flipped faces of real LoD2 models; a
  // point under an open roof-only surface is outside (one back hit). A
  // view inside the model breaks the clearance however far its nearest
  // face is. False for a non-finite point.
  bool IsInside(const Eigen::Vector3d& point) const;

  size_t triangle_count() const;

 private:
  struct Impl;
  explicit RayCaster(std::unique_ptr<Impl> impl);
  std::unique_ptr<Impl> impl_;
};

}  // namespace vantage::visibility
