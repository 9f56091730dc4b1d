#pragma once

// Geodesy a ground station relies on: which UTM zone to plan a geographic
// scene in, true north (meridian convergence) and heights in the references
// mission formats need (above mean sea level, above the WGS84 ellipsoid).
// What is converted with which grid, and what is not available, is in
// docs/geodesy.md.
//
// CRS arguments are what CrsTransformer accepts (EPSG:<code>, WKT); LOCAL
// has no geodetic meaning and is refused (InvalidArgument) by everything
// here. Thread safety: free functions are thread safe; a GridNorth or
// HeightConverter instance owns a PROJ context and is not.

#include <Eigen/Core>
#include <memory>
#include <optional>
#include <string>
#include <string_view>

#include "absl/status/statusor.h"

namespace vantage::geo {

// The WGS84 / UTM CRS of the standard 6-degree zone holding (lon, lat), in
// degrees: "EPSG:326zz" north of the equator (lat >= 0), "EPSG:327zz"
// south. The Norway (32V) and Svalbard (31X-37X) exceptions are NOT
// applied: a scene there is planned in its standard zone, which is still a
// conformal metric projection (scale error grows with the distance from the
// central meridian, under 0.1 % within the zone's 3 degrees). InvalidArgument
// for non-finite values or a latitude outside UTM's 80 S .. 84 N.
absl::StatusOr<std::string> UtmCrsFor(double lon_deg, double lat_deg);

// Whether the horizontal coordinates of `crs` are angles (a 2D or 3D
// geographic CRS, or a compound CRS over one; e.g. EPSG:4326, EPSG:4979,
// EPSG:4326+5773) rather than lengths (a projected CRS). Such scenes must
// not be planned as if degrees were metres. InvalidArgument for LOCAL or an
// unreadable CRS.
absl::StatusOr<bool> IsGeographicCrs(std::string_view crs);

// Meridian convergence of a projected CRS: the angle, clockwise, from true
// north to grid north at a point. A direction of grid azimuth g has true
// azimuth g + convergence. It is measured, not taken from a series
// formula: the point goes to the CRS's own geographic base CRS, a step of
// 1e-6 degrees north along the meridian comes back, and the grid azimuth
// of that step is -convergence (so the sign is right whatever PROJ's
// proj_factors convention is). For UTM 31N at 4.37 E, 52 N it is about
// +1.08 deg; for RD New (EPSG:28992) in Delft about -0.80 deg; 0 for a
// geographic CRS (its axes are the meridian and the parallel).
class GridNorth {
 public:
  // InvalidArgument for LOCAL or an unreadable CRS; FailedPrecondition if
  // PROJ cannot relate it to its geographic base CRS.
  static absl::StatusOr<std::unique_ptr<GridNorth>> Create(
      std::string_view crs);
  ~GridNorth();
  GridNorth(const GridNorth&) = delete;
  GridNorth& operator=(const GridNorth&) = delete;

  // Radians, in (-pi, pi]; `p` in the CRS (easting, northing; z unused).
  // InvalidArgument outside the projection's domain.
  absl::StatusOr<double> ConvergenceRad(const Eigen::Vector3d& p) const;

 private:
  struct Impl;
  explicit GridNorth(std::unique_ptr<Impl> impl);
  std::unique_ptr<Impl> impl_;
};

// Heights of one position besides its height in the scene CRS, metres.
struct ReferenceHeights {
  // Above mean sea level (HeightConverter::amsl_datum says which).
  std::optional<double> amsl_m;
  // Above the WGS84 ellipsoid.
  std::optional<double> ellipsoidal_m;
};

// EGM96 geoid undulation N (height of the geoid above the WGS84
// ellipsoid), metres, at (lon, lat) degrees, from proj-data's
// egm96_15.gtx (15' grid, bilinear). FailedPrecondition when the grid is
// not installed (PROJ would otherwise fall back to a ballpark N = 0).
absl::StatusOr<double> Egm96UndulationM(double lon_deg, double lat_deg);

// Converts heights given in a scene CRS's vertical reference into heights
// above mean sea level and above the WGS84 ellipsoid. Rules (see
// docs/geodesy.md):
//  - a vertical datum of gravity-related heights (compound CRS such as
//    EPSG:7415 = RD New + NAP, or EPSG:4326+5773 = EGM96 heights): amsl =
//    z, that datum taken as mean sea level (amsl_datum names it);
//    ellipsoidal through PROJ when it has a real (non-ballpark)
//    transformation with installed grids (EGM96: egm96_15.gtx), otherwise
//    z + N_EGM96 (the datum approximated by the EGM96 geoid, stated in
//    ellipsoidal_method);
//  - ellipsoidal heights (a 3D geographic CRS such as EPSG:4979, or a 3D
//    projected one): ellipsoidal = z, amsl = z - N_EGM96;
//  - a 2D CRS without a vertical datum: neither, unless the caller states
//    the heights' reference (`stated_vertical`: a vertical CRS such as
//    "EPSG:5709", or "EPSG:4979" for ellipsoidal heights).
// PROJ's ballpark vertical transformation (identity: h = H) is never used.
class HeightConverter {
 public:
  // InvalidArgument for LOCAL, an unreadable CRS, or a `stated_vertical`
  // that is neither a vertical CRS nor EPSG:4979 (or that contradicts a
  // vertical datum the scene CRS already has).
  static absl::StatusOr<std::unique_ptr<HeightConverter>> Create(
      std::string_view scene_crs, std::string_view stated_vertical = "");
  ~HeightConverter();
  HeightConverter(const HeightConverter&) = delete;
  HeightConverter& operator=(const HeightConverter&) = delete;

  // `p` in the scene CRS (easting/longitude, northing/latitude, height in
  // its vertical reference). Unavailable references are unset.
  // InvalidArgument if PROJ cannot transform the point.
  absl::StatusOr<ReferenceHeights> Convert(const Eigen::Vector3d& p) const;

  // Which mean sea level amsl_m is and how it was obtained; "" when amsl
  // heights are not available.
  const std::string& amsl_datum() const;
  // How ellipsoidal_m is obtained (grid or approximation); "" when not
  // available.
  const std::string& ellipsoidal_method() const;
  // Why a reference is missing (e.g. "heights' vertical datum unknown"),
  // "" when both are available.
  const std::string& limitation() const;

 private:
  struct Impl;
  explicit HeightConverter(std::unique_ptr<Impl> impl);
  std::unique_ptr<Impl> impl_;
};

}  // namespace vantage::geo
