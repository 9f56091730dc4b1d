#pragma once

// District-scale `repair` (docs/district.md): a repair job with
// tile_size_m > 0 detects and clusters once, submits one `repair_tile`
// sub-job per tile that owns a cluster (idempotency key
// "<parent id>/tile/<i>", labels vantage.parent and vantage.tile), runs
// queued tiles itself while any is queued (work stealing through
// SubJobs::RunOneQueued) and otherwise waits for the other replicas'
// workers, then merges the tiles' viewpoints and routes them once over the
// whole district's obstacle surface. Each tile reads its clusters and
// ROIs from the parent's "tile/<i>/input.json" artifact and only its crop
// of the point cloud. Cancelling the parent cancels its
// tiles; a tile's failure fails the parent, naming the tile.

#include <string>

#include "core/repair/repair_pipeline.h"
#include "server/pipelines/job_kind.h"

namespace vantage::server {

// Labels of a tile sub-job and the artifact it writes.
inline constexpr char kParentLabel[] = "vantage.parent";
inline constexpr char kTileLabel[] = "vantage.tile";
inline constexpr char kTileArtifact[] = "tile.json";
inline constexpr char kRepairTileKind[] = "repair_tile";

// The parent's artifact holding tile i's input (repair::TileInputToJson):
// written while the parent runs (SubJobs::PutOwnArtifacts), read by the
// tile through the vantage.parent label.
inline std::string TileInputArtifact(int tile) {
  return "tile/" + std::to_string(tile) + "/input.json";
}

// The parent's pipeline (RepairJobKind's, when tile_size_m > 0).
// FailedPrecondition without SubJobs (outside a worker) and for a tile
// sub-job that failed or was cancelled elsewhere; Cancelled.
absl::StatusOr<JobOutput> RunDistrictRepair(const JobInput& input,
                                            const repair::RepairParams& params,
                                            const CancelToken& cancel,
                                            ProgressSink& progress);

// The internal `repair_tile` kind (pipelines/registry.h InternalJobKinds):
// the parent's scenes and params, its tile index in the vantage.tile
// label; result: the tile's viewpoints and Table 1 rows as the
// "tile.json" artifact (repair::TileViewpointsToJson).
JobKind RepairTileJobKind();

}  // namespace vantage::server
