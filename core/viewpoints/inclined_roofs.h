#pragma once

// Inclined-roof viewpoint retention, paper 000 section 2.2: a viewpoint
// that lies outside the keep range of the ROIs is restored when it helps
// to observe a highly inclined roof part (> 60 deg): within its search
// range, the space between the cones 15 and 30 deg off its plumb line, lies
// a 1 x 1 m cell inclined more than 60 deg whose azimuth interval contains
// the direction from the cell to the viewpoint. Cell orientations come from
// LiDAR normals binned on a hemisphere of 6 elevation x 8 azimuth intervals
// (15 / 45 deg); the fullest bin is the cell's orientation (Fig. 5).

#include <Eigen/Core>
#include <vector>

#include "core/common/params.h"
#include "core/geometry/polygon.h"
#include "core/viewpoints/nadir_network.h"

namespace vantage::viewpoints {

struct InclinedRoofParams {
  double cell_size_m = 1.0;
  double min_inclination_rad = 1.0471975511965976;  // 60 deg
  double cone_min_rad = 0.2617993877991494;         // 15 deg
  double cone_max_rad = 0.5235987755982988;         // 30 deg
  int elevation_bins = 6;
  int azimuth_bins = 8;
  int min_points_per_cell = 3;
  // LAS classes whose returns orient the cells: roof points only.
  // Vegetation and walls inside the ROI buffer would make spurious steep
  // cells. Building (6) only: AHN has no vegetation classes, its trees are
  // unclassified (1). When the cloud has none of these classes, every point
  // is used.
  std::vector<uint8_t> point_classes = {6};

  template <typename V>
  void VisitParams(V& v) {
    v.Double("inclined_cell_m", cell_size_m,
             {.unit = "m",
              .min = 0.1,
              .max = 10,
              .help = "cell edge of the roof orientation raster"});
    v.Double("min_inclination_deg", min_inclination_rad,
             {.unit = "deg",
              .scale = params::kDegToRad,
              .min = 0,
              .max = 90,
              .help = "a cell steeper than this keeps viewpoints that see "
                      "it (paper: 60)"});
    v.Double("cone_min_deg", cone_min_rad,
             {.unit = "deg",
              .scale = params::kDegToRad,
              .min = 0,
              .max = 89,
              .help = "inner cone of a viewpoint's inclined-roof search range "
                      "(paper: 15)"});
    v.Double("cone_max_deg", cone_max_rad,
             {.unit = "deg",
              .scale = params::kDegToRad,
              .min = 1,
              .max = 89,
              .help = "outer cone of the search range (paper: 30)"});
    v.Int("elevation_bins", elevation_bins,
          {.min = 1,
           .max = 90,
           .help = "hemisphere elevation intervals (paper: 6 = 15 deg)"});
    v.Int("azimuth_bins", azimuth_bins,
          {.min = 1,
           .max = 360,
           .help = "hemisphere azimuth intervals (paper: 8 = 45 deg)"});
    v.Int("min_points_per_cell", min_points_per_cell,
          {.min = 1, .max = 10000, .help = "returns needed to orient a cell"});
    v.Classes("inclined_roof_classes", point_classes,
              {.help = "LAS classes whose returns orient the cells (AHN: 6 "
                       "building; its trees are unclassified)"});
  }
  void CheckCrossFields(params::ValidateVisitor& v) const {
    if (!(cone_min_rad < cone_max_rad))
      v.Fail("cone_min_deg", "must be below cone_max_deg");
  }
};

struct OrientedCell {
  Eigen::Vector3d center = Eigen::Vector3d::Zero();  // plan centre, mean z
  int elevation_bin = 0;  // of the normal above the horizon, 0 = 0..15 deg
  int azimuth_bin = 0;  // of the normal's plan direction, clockwise from north
  double inclination_rad = 0;  // of the roof: 90 deg - normal elevation
};

// Bins the points (with unit normals) that fall inside `region` (plan
// rings; all points if empty) and whose LAS class is in
// params.point_classes into cells and orients each cell. `classes` is
// parallel to `points`; empty means the cloud has no classes and every
// point counts.
std::vector<OrientedCell> OrientCells(
    const std::vector<Eigen::Vector3d>& points,
    const std::vector<Eigen::Vector3d>& normals,
    const std::vector<uint8_t>& classes,
    const std::vector<geometry::Ring2>& region,
    const InclinedRoofParams& params);

// True if `v` supports observing the inclined `cell` (the two criteria
// above).
bool SupportsInclinedCell(const Viewpoint& v, const OrientedCell& cell,
                          const InclinedRoofParams& params);

// The removed viewpoints worth keeping, marked kept_for_inclined_roof.
std::vector<Viewpoint> RetainInclinedRoofViewpoints(
    const std::vector<Viewpoint>& removed,
    const std::vector<OrientedCell>& cells, const InclinedRoofParams& params);

}  // namespace vantage::viewpoints
