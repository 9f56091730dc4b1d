#pragma once

// District-scale `repair` split into tiles (docs/district.md): which tile
// owns which cluster of ROIs, the part of the point cloud a tile needs, a
// tile's viewpoint output as JSON (the sub-job's artifact), and the merge
// of every tile's output into the one list the fan-in routes.
//
// Ownership: a cluster belongs to the tile containing its reference point
// (the centre of its plan box), so a cluster whose ROIs straddle a tile
// border is planned exactly once, by one tile, with its whole box.
// Clusters are the unit because sec. 2.2 plans one network per cluster:
// splitting one at a border would change its flying height and baseline.
//
// Frame: scene CRS, metres. Pure functions; thread safety: reentrant.

#include <Eigen/Core>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

#include "absl/status/statusor.h"
#include "core/detect/roi_clustering.h"
#include "core/geometry/point_cloud.h"
#include "core/repair/repair_pipeline.h"

namespace vantage::repair {

// Tile (ix, iy) is [ix s, (ix + 1) s) x [iy s, (iy + 1) s) in the scene
// CRS: a grid aligned to the CRS origin, so tiles do not move when the
// scenes' extents do.
struct TileKey {
  int64_t ix = 0;
  int64_t iy = 0;
  bool operator==(const TileKey&) const = default;
};

// InvalidArgument unless size_m > 0 and p is finite.
absl::StatusOr<TileKey> TileOf(const Eigen::Vector2d& p, double size_m);

// The reference point of a cluster: the centre of its plan box.
Eigen::Vector2d ClusterReferencePoint(const detect::RoiCluster& c);

// One tile with work: the clusters it owns (ascending indices into the
// cluster list) and the plan box of the point cloud its sub-job needs
// (their boxes' union grown by the margin).
struct TileWork {
  TileKey key;
  std::vector<int> clusters;
  Eigen::Vector2d crop_min = Eigen::Vector2d::Zero();
  Eigen::Vector2d crop_max = Eigen::Vector2d::Zero();
};

// The tiles that own at least one cluster, ordered by (iy, ix): their
// position in this list is the sub-job's tile index. Every cluster is in
// exactly one tile. InvalidArgument for size_m <= 0, margin_m < 0 or a
// non-finite box.
absl::StatusOr<std::vector<TileWork>> AssignClustersToTiles(
    const std::vector<detect::RoiCluster>& clusters, double size_m,
    double margin_m);

// The least margin at which a tile's crop holds everything its clusters'
// planning touches (docs/district.md, "Margin"): the nadir grid reaches
// one baseline beyond a cluster's box (sec. 2.2, at start_overlap over the
// larger footprint side at the flying height that meets the GSD, eq. 1,
// or the minimum relative height if higher), the clearance and occlusion
// tests reach the dilated and the scene rasters there, and both rasters
// differ from the whole district's only within a safety distance and two
// cells of the crop's edge. A district job crops with
// max(tile_margin_m, this), so a small margin cannot change the plan.
double RequiredTileMarginM(const RepairParams& params);

// The points (and their classes) whose plan position lies in
// [min, max] (closed), in their original order.
geometry::PointCloud CropCloud(const geometry::PointCloud& cloud,
                               const Eigen::Vector2d& min,
                               const Eigen::Vector2d& max);

// What the parent hands a tile's sub-job (its input artifact), so the tile
// neither re-reads the city model nor repeats the detection: the tile's
// work and the parent's clusters and ROIs it plans, under their indices in
// the parent's lists (Table 1 rows and viewpoints name them).
struct TileInput {
  int tile = 0;
  TileWork work;
  int roi_count = 0;      // of the parent's detection
  int cluster_count = 0;  // of the parent's clustering
  // work.clusters' clusters, in that order.
  std::vector<detect::RoiCluster> clusters;
  // Their members: (index, ROI), ascending index.
  std::vector<std::pair<int, detect::Roi>> rois;
};

// The input of tile `tile` from the parent's detection and clusters.
// InvalidArgument for a cluster or member index out of range.
absl::StatusOr<TileInput> MakeTileInput(
    int tile, const TileWork& work, const detect::DetectionResult& detection,
    const std::vector<detect::RoiCluster>& clusters);

// The parent's lists as PlanClusterViewpoints takes them, sized as the
// parent's, with only this tile's clusters and their ROIs filled (the
// others default-constructed: the tile never reads them).
void ExpandTileInput(const TileInput& in, detect::DetectionResult* detection,
                     std::vector<detect::RoiCluster>* clusters);

// JSON (exact: doubles round-trip) and back. The parser refuses anything
// it did not write: InvalidArgument naming the first bad member (wrong
// type, missing member, non-finite number, a count beyond 10^6, an index
// out of range, a member ROI missing, clusters that are not work.clusters).
std::string TileInputToJson(const TileInput& in);
absl::StatusOr<TileInput> TileInputFromJson(std::string_view json);

// What a tile's sub-job hands the fan-in.
struct TileViewpoints {
  int tile = 0;
  std::vector<int> clusters;  // ascending, as assigned
  ViewpointPlan plan;         // rows and viewpoints of those clusters
  double seconds = 0;         // the sub-job's own run time
  // Of which reading the scenes and repeating the detection (the
  // duplicated work of a tile).
  double setup_seconds = 0;
  int64_t cropped_points = 0;
  std::string worker;  // lease owner that ran it
};

// JSON (the sub-job's artifact) and back. The parser refuses anything it
// did not write: InvalidArgument naming the first bad member (wrong type,
// missing member, non-finite number, a count beyond 10^6).
std::string TileViewpointsToJson(const TileViewpoints& t);
absl::StatusOr<TileViewpoints> TileViewpointsFromJson(std::string_view json);

// The fan-in's input for routing: every cluster's row and viewpoints in
// cluster order (row i is cluster i; viewpoints cluster by cluster, each
// cluster's in its tile's order), whatever order the tiles arrive in.
// InvalidArgument when a cluster is in no tile or in two, a tile's rows do
// not match its clusters, or a viewpoint names a cluster its tile does not
// own.
absl::StatusOr<ViewpointPlan> MergeTileViewpoints(
    int cluster_count, const std::vector<TileViewpoints>& tiles);

}  // namespace vantage::repair
