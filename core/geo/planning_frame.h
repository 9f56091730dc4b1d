#pragma once

// The metric frame a scene is planned in. A projected scene is planned in
// its own CRS; a geographic one (degrees: EPSG:4326, EPSG:4979, ...) in the
// UTM zone of its centroid, so that legs, distances and detours are metres
// (issue 8: degrees were routed as if they were metres). Missions carry
// planning-CRS positions and WGS84 coordinates, so output goes back to
// geographic coordinates through `to_wgs84`. Heights pass through the
// horizontal change unchanged and keep the scene's vertical reference.
//
// Not thread safe (owns PROJ contexts); one per job.

#include <Eigen/Core>
#include <memory>
#include <span>
#include <string>

#include "absl/status/statusor.h"
#include "core/geo/crs_transformer.h"
#include "core/geo/geodesy.h"

namespace vantage::geo {

struct PlanningFrame {
  std::string scene_crs;
  // The CRS the planner works in (== scene_crs unless geographic).
  std::string crs;
  bool reprojected = false;
  // Scene CRS -> planning CRS; null when they are the same.
  std::unique_ptr<CrsTransformer> to_planning;
  // Planning CRS -> WGS84; null for LOCAL scenes.
  std::unique_ptr<CrsTransformer> to_wgs84;
  // Heights of planning-CRS positions in other references; null for LOCAL.
  std::unique_ptr<HeightConverter> heights;
  // Grid north of the planning CRS; null for LOCAL.
  std::unique_ptr<GridNorth> grid_north;

  // A scene-CRS position in the planning CRS (identity when the same).
  absl::StatusOr<Eigen::Vector3d> ToPlanning(const Eigen::Vector3d& p) const;
};

// The frame for a scene in `scene_crs` whose positions are `positions`
// (their centroid picks the UTM zone). InvalidArgument for no positions
// with a geographic CRS, or a CRS PROJ cannot handle.
absl::StatusOr<PlanningFrame> PlanningFrameFor(
    const std::string& scene_crs, std::span<const Eigen::Vector3d> positions);

}  // namespace vantage::geo
