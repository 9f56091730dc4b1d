#pragma once

// The only door to PCL (point cloud library): normals by local plane fits
// and Poisson surface reconstruction (Kazhdan et al. 2006). PCL headers stay
// in pcl_adapter.cc; each translation unit that includes them costs ~7 s and
// 0.6 GB to compile here.
//
// Coordinates are scene CRS metres; they are shifted to the cloud's centre
// before PCL's single-precision points. Thread safety: the functions are
// reentrant.

#include <Eigen/Core>
#include <vector>

#include "absl/status/statusor.h"
#include "core/common/cancel.h"
#include "core/geometry/mesh.h"

namespace vantage::pcl_adapter {

// Unit normals from a plane fit to each point's k nearest neighbours
// (pcl::NormalEstimation), flipped to point up (+z): airborne LiDAR sees
// surfaces from above; near-vertical ones (walls) point away from the higher
// points within 2.5 m (outward). Points whose neighbourhood is degenerate
// get (0, 0, 1). InvalidArgument for k < 3 or fewer than k points.
absl::StatusOr<std::vector<Eigen::Vector3d>> EstimateNormals(
    const std::vector<Eigen::Vector3d>& points, int k);

// Poisson surface reconstruction (pcl::Poisson) of oriented points at octree
// `depth` (8-10 for a city block). Returns a closed triangle mesh.
//
// Cancellation: PCL's reconstruction has no cancel hook and runs for
// seconds, so it runs in a forked child process that streams the mesh back
// through a pipe; the parent polls `cancel` every 10 ms while it waits and
// kills the child (SIGKILL) when it is set: Cancelled within ~10 ms plus
// the kill, whatever phase PCL is in. The child only runs PCL on its
// copy-on-write view of the inputs and _exit()s (no locks of other threads
// are taken: it writes to a pipe and to its own /dev/null stdout). Its
// memory does not count in the caller's RSS (getrusage RUSAGE_CHILDREN).
// Internal if the child fails or dies.
absl::StatusOr<geometry::TriangleMesh> PoissonSurface(
    const std::vector<Eigen::Vector3d>& points,
    const std::vector<Eigen::Vector3d>& normals, int depth,
    const CancelToken& cancel = NeverCancelled());

}  // namespace vantage::pcl_adapter
