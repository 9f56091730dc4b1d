#pragma once

// The mission preview: one PNG a person attaches to a work order (issue
// 11, "Also for reports and tickets"). A plan view of the scene footprints,
// the regions of interest, the viewpoints and every drone's route in its
// own colour (core/report/palette.h), take-off / home markers, waypoint
// order, a scale bar, a north arrow, a legend (drone k: length, waypoints,
// flight time) and a title (job id, type, CRS).
//
// Frame: every coordinate is (easting, northing) in one projected CRS,
// metres (the missions' planning CRS: the scene's, or the UTM zone of a
// geographic scene). The plot is isotropic (one metre is the same number
// of pixels along both axes) and +y is up, so the north arrow points to
// grid north of that CRS, which differs from true north by the meridian
// convergence (docs/geodesy.md); the arrow says "grid north".
//
// Rendering is Cairo's image surface (ARGB32) with its "toy" text API and
// the default sans face that fontconfig resolves (no font file is shipped
// or downloaded). The output is deterministic: the same inputs, Cairo and
// fonts give the same bytes (no time stamp in the PNG).
//
// Thread safety: RenderPreview is a pure function; concurrent calls are
// safe (each uses its own surface).

#include <Eigen/Core>
#include <optional>
#include <string>
#include <vector>

#include "absl/status/statusor.h"
#include "core/geometry/polygon.h"

namespace vantage::report {

// A region of interest (paper 000 sec. 2.1): rings[0] outer (any
// orientation), the others holes (filled even-odd).
struct PreviewRoi {
  std::vector<geometry::Ring2> rings;
};

// One viewpoint (a camera position to photograph from).
struct PreviewViewpoint {
  Eigen::Vector2d position = Eigen::Vector2d::Zero();
  // The drone that flies it (its colour), or -1: drawn in grey.
  int uav_index = -1;
};

// What kind of point of a route a vertex is: survey points are numbered in
// flying order; transit points (climbs, detours) and the returns home are
// only passed through.
enum class RoutePointKind { kTakeoff, kSurvey, kReturn, kTransit };

struct PreviewRoutePoint {
  Eigen::Vector2d position = Eigen::Vector2d::Zero();
  RoutePointKind kind = RoutePointKind::kSurvey;
};

// One drone's flight in flying order (take-off first).
struct PreviewRoute {
  int uav_index = 0;  // >= 0; picks the colour
  std::vector<PreviewRoutePoint> points;
  // Take-off position (where sorties return to); drawn as a triangle.
  std::optional<Eigen::Vector2d> home;
  // For the legend.
  double length_m = 0;       // 3D length flown
  double flight_time_s = 0;  // 0: not computed (the legend says so)
  int survey_waypoints = 0;  // photo waypoints
  int sortie_count = 1;
};

struct PreviewInput {
  std::string title;     // e.g. "job-1234 · repair"
  std::string crs;       // e.g. "EPSG:7415"; shown in the title line
  std::string subtitle;  // a second line (notes), may be empty
  // Scene footprints (building outlines): filled as one path with the
  // non-zero winding rule after orienting every ring counter-clockwise, so
  // overlapping or adjacent rings (a building's triangles) fill as their
  // union without seams.
  std::vector<geometry::Ring2> footprint_fill;
  // The footprints' outlines, stroked (open polylines; close a ring by
  // repeating its first point).
  std::vector<std::vector<Eigen::Vector2d>> footprint_outline;
  // Extents of scenes without outlines (a point cloud's bbox): dashed.
  std::vector<geometry::Ring2> extents;
  std::vector<PreviewRoi> rois;
  std::vector<PreviewViewpoint> viewpoints;
  std::vector<PreviewRoute> routes;  // any order; drawn by uav_index
};

struct PreviewOptions {
  int width_px = 1600;   // 32..8192
  int height_px = 1200;  // 32..8192
  // The map shows the routes, homes, viewpoints and ROIs (or, without
  // them, the footprints and extents) plus this share of their extent on
  // every side.
  double margin_fraction = 0.08;
  // Smallest extent shown, metres: one point or a zero-extent input still
  // gets a map with a scale bar.
  double min_extent_m = 20;
  // Survey waypoints are numbered (1 = first photo of the drone); with
  // more than this many per drone, only every k-th is, so that at most
  // this many labels are drawn (the first and last always).
  int max_order_labels_per_route = 30;
};

// Where the map of a preview lies in the image and how world coordinates
// map to pixels: px = offset_x + (x - x0) * scale, py = offset_y - (y - y0)
// * scale (pixel y grows downwards). Exposed for tests and for callers that
// annotate the image.
struct PreviewFrame {
  double x0 = 0, y0 = 0;              // world point at the map's centre, metres
  double scale = 1;                   // pixels per metre
  double offset_x = 0, offset_y = 0;  // the map centre, pixels
  // The map area, pixels (left, top, width, height).
  double map_left = 0, map_top = 0, map_width = 0, map_height = 0;
  // The scale bar: its length in metres (1, 2 or 5 times a power of ten)
  // and its left end and baseline, pixels.
  double scale_bar_m = 0;
  double scale_bar_left_px = 0, scale_bar_y_px = 0;

  Eigen::Vector2d ToPixel(const Eigen::Vector2d& world) const {
    return {offset_x + (world.x() - x0) * scale,
            offset_y - (world.y() - y0) * scale};
  }
};

// The frame RenderPreview uses for `input` and `options`. InvalidArgument
// for an image size out of range, a non-finite coordinate or a coordinate
// beyond 1e9 m (no projected CRS has one).
absl::StatusOr<PreviewFrame> ComputePreviewFrame(const PreviewInput& input,
                                                 const PreviewOptions& options);

// The preview as PNG bytes (8-bit RGBA, options.width_px x
// options.height_px). An input with nothing to draw still renders (an
// empty map with the title, scale bar and north arrow). InvalidArgument as
// ComputePreviewFrame; Internal if Cairo fails (out of memory).
absl::StatusOr<std::string> RenderPreview(const PreviewInput& input,
                                          const PreviewOptions& options = {});

// "1 m", "20 m", "500 m", "1 km", "2 km": how the scale bar is labelled.
std::string ScaleBarLabel(double metres);

// The largest 1, 2 or 5 x 10^k metres not above `max_m` (> 0); what the
// scale bar shows for a map whose bar may be at most `max_m` long.
double NiceScaleLength(double max_m);

}  // namespace vantage::report
