#pragma once

// Model-vs-LiDAR error detection, paper 000 ("Efficient UAV flight planning
// for LoD2 city model improvement"), section 2.1: per building, the
// modelled roof area is rasterised; modelled cells without LiDAR support are
// no-data cells, and points whose orthogonal distance to the roof face
// above/below them exceeds a threshold are outliers (Oude Elberink &
// Vosselman 2011). Connected clusters of either kind larger than a minimum
// area become regions of interest (ROIs).

#include <Eigen/Core>
#include <string>
#include <vector>

#include "absl/status/statusor.h"
#include "core/common/cancel.h"
#include "core/common/params.h"
#include "core/common/progress.h"
#include "core/detect/cell_mask.h"
#include "core/geometry/point_cloud.h"
#include "core/io/cityjson_reader.h"

namespace vantage::detect {

enum class ErrorKind {
  kNoData,   // modelled roof without LiDAR points
  kOutlier,  // LiDAR points off the modelled roof face
};

std::string_view ErrorKindName(ErrorKind kind);  // "no_data" / "outlier"

struct Roi {
  std::string building_id;
  ErrorKind kind = ErrorKind::kOutlier;
  // Plan outline of the detected cells (scene CRS, metres) and the same
  // region buffered by DetectionParams::buffer_m.
  std::vector<geometry::Ring2> polygon;
  std::vector<geometry::Ring2> buffered_polygon;
  double area_m2 = 0;  // detected area
  double buffered_area_m2 = 0;
  // Orthogonal point-to-face distances of the region's outlier points,
  // metres (signed mean: positive = points above the model); 0 for no-data.
  double mean_deviation_m = 0;
  double max_deviation_m = 0;
  int point_count = 0;
  // Modelled roof heights over the region (for clustering), metres.
  double roof_height_m = 0;
  double min_roof_height_m = 0;
  double max_roof_height_m = 0;
  Eigen::Vector2d centroid = Eigen::Vector2d::Zero();
};

struct DetectionParams {
  // Raster cell edge, metres.
  double cell_size_m = 0.5;
  // |orthogonal distance| above which a point is an outlier, metres.
  double outlier_threshold_m = 0.5;
  // A cell is an outlier cell when at least this fraction of its points are
  // outliers (robust to single noisy returns).
  double outlier_cell_fraction = 0.5;
  // Clusters smaller than this are ignored, m^2 (paper: 2 m^2).
  double min_area_m2 = 2.0;
  // ROI buffer, metres.
  double buffer_m = 1.5;
  // Morphological opening (an addition to the paper, measured in
  // tests/core/detect): removes empty cells that are only sampling gaps (at
  // 10 pts/m^2, 8 % of 0.5 m cells are empty by chance) and one-cell
  // outlier seams along face borders. The square structuring element is
  // 2 r wide (rounded to cells): r = 0.5 m (2 x 2 cells of 0.5 m) keeps a
  // 1 m wide dormer, the old 3 x 3 cells erased everything narrower than
  // 1.5 m. 0 disables.
  double opening_radius_m = 0.5;
  // Survey coverage raster: a modelled cell without points is a no-data
  // error only inside cells of this size that hold any return.
  double coverage_cell_m = 5.0;
  // Roof faces steeper than this are walls mislabelled as roofs (no
  // nadir evidence either way), radians.
  double max_roof_slope_rad = 80 * params::kDegToRad;
  // LAS classes taken as roof evidence (AHN: 6 = building). When the cloud
  // has none of them, every point is used.
  std::vector<uint8_t> point_classes = {6};

  template <typename V>
  void VisitParams(V& v) {
    v.Double("cell_size_m", cell_size_m,
             {.unit = "m", .min = 0.05, .max = 10, .help = "raster cell edge"});
    v.Double("outlier_threshold_m", outlier_threshold_m,
             {.unit = "m",
              .min = 0.01,
              .max = 50,
              .help = "absolute point-to-roof distance above which a point is "
                      "an outlier"});
    v.Double("min_area_m2", min_area_m2,
             {.unit = "m2", .min = 0, .max = 1e6, .help = "smallest ROI"});
    v.Double("buffer_m", buffer_m,
             {.unit = "m", .min = 0, .max = 50, .help = "ROI buffer"});
    v.Double("outlier_cell_fraction", outlier_cell_fraction,
             {.min = 0,
              .max = 1,
              .min_exclusive = true,
              .help = "a cell is an outlier cell when this share of its "
                      "points are outliers"});
    v.Double("opening_radius_m", opening_radius_m,
             {.unit = "m",
              .min = 0,
              .max = 5,
              .help = "morphological opening of the error masks: a square "
                      "2 r wide; errors narrower are dropped (0: none)"});
    v.Double("coverage_cell_m", coverage_cell_m,
             {.unit = "m",
              .min = 0.5,
              .max = 100,
              .help = "no-data errors only inside cells of this size that "
                      "hold any LiDAR return"});
    v.Double("max_roof_slope_deg", max_roof_slope_rad,
             {.unit = "deg",
              .scale = params::kDegToRad,
              .min = 45,
              .max = 90,
              .help = "roof faces steeper than this are treated as walls"});
    v.Classes("detection_classes", point_classes,
              {.help = "LAS classes of the roof evidence (AHN: 6 building)"});
  }
  absl::Status Validate() const { return params::ValidateParams(*this); }
};

struct BuildingReport {
  std::string id;
  int modelled_cells = 0;
  // Modelled cells inside the survey's coverage (see DetectModelErrors).
  int covered_cells = 0;
  int no_data_cells = 0;
  int outlier_cells = 0;
  int points = 0;
};

struct DetectionResult {
  std::vector<Roi> rois;
  std::vector<BuildingReport> buildings;
  bool used_all_classes = false;  // the cloud had none of point_classes
};

// A modelled cell without points is a no-data cell only inside the
// survey's coverage: 5 m cells holding any LiDAR point (any class) plus the
// empty regions they enclose; buildings beyond the tile edge get no ROIs.
// InvalidArgument for bad params; Cancelled when cancelled (checked per
// building). Reports stage "detect".
absl::StatusOr<DetectionResult> DetectModelErrors(
    const io::CityModel& model, const geometry::PointCloud& cloud,
    const DetectionParams& params, const CancelToken& cancel,
    ProgressSink& progress);

}  // namespace vantage::detect
