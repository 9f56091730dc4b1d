#pragma once

#include <Eigen/Core>
#include <memory>
#include <string>
#include <string_view>
#include <vector>

#include "absl/status/statusor.h"

namespace vantage::geo {

// CRS arguments below are, unless said otherwise, any definition PROJ reads
// offline: "EPSG:<code>" (what the API accepts), WKT1 in its OGC or ESRI
// dialect (what LAS files carry) or WKT2. "LOCAL" (any case) names an
// engineering frame with no geodetic reference.
//
// Thread safety: the free functions are thread safe (each creates its own
// PROJ context); a CrsTransformer instance is not.

// "LOCAL" (any case) names an engineering frame with no geodetic reference.
bool IsLocalCrs(std::string_view crs);

// OK for "LOCAL" and for any "EPSG:<code>" that PROJ knows as a CRS (checked
// against the PROJ database shipped in proj-data; no network).
absl::Status ValidateCrs(std::string_view crs);

// For messages: "EPSG:7415 (Amersfoort / RD New + NAP height)", or for a
// WKT its name and, when PROJ identifies it with certainty, its EPSG code:
// "WKT 'NAD83(HARN) / Oregon GIC Lambert (ft)' (= EPSG:2994)". Never fails;
// an unreadable definition is quoted (truncated).
std::string DescribeCrs(std::string_view crs);

// Whether the two CRSs place the same easting/northing at the same point on
// the ground: their horizontal components (the first of a compound CRS,
// without a WKT1 TOWGS84 binding) are the same CRS in PROJ's sense
// (PJ_COMP_EQUIVALENT: same datum, projection, parameters and units,
// whatever they are called). So EPSG:28992 and EPSG:7415 (RD New + NAP)
// agree; an ESRI WKT of RD New agrees with EPSG:28992. LOCAL agrees only
// with LOCAL. InvalidArgument if PROJ cannot read either.
absl::StatusOr<bool> HorizontalCrsEquivalent(std::string_view a,
                                             std::string_view b);

// Whether both CRSs state a vertical datum and the two differ (e.g. NAP
// and EVRF2007 heights): a horizontal transformation would then mix
// heights. False when either has no vertical component. InvalidArgument if
// PROJ cannot read either (LOCAL has no vertical component).
absl::StatusOr<bool> VerticalDatumsDiffer(std::string_view a,
                                          std::string_view b);

// OK when PROJ has a horizontal transformation from `source` to `target`
// (or both are LOCAL); FailedPrecondition naming both otherwise (LOCAL vs
// a geodetic CRS, an engineering WKT vs EPSG, ...).
absl::Status CheckHorizontalTransformExists(std::string_view source,
                                            std::string_view target);

// How far apart on the ground, in metres, the same coordinate tuples land
// when read in `file_crs` and in `declared_crs`: for each horizontal point
// (easting/northing, or lon/lat degrees for geographic CRSs) both readings
// are converted to WGS84 and their great-circle distance taken (sphere of
// radius 6371008.8 m; the 1 m decision needs nothing finer). +infinity when
// a point does not convert in one of them (e.g. metres read as degrees).
// The maximum over `points` is returned; 0 without transforming when the
// horizontal CRSs are equivalent (HorizontalCrsEquivalent). InvalidArgument
// for LOCAL or a definition PROJ cannot read.
absl::StatusOr<double> MaxHorizontalDisagreementM(
    std::string_view file_crs, std::string_view declared_crs,
    const std::vector<Eigen::Vector2d>& points);

struct Geodetic {
  double latitude_rad = 0;
  double longitude_rad = 0;
};

// Converts coordinates between two CRSs with PROJ. Axis order is always
// easting/longitude first, northing/latitude second, whatever the CRS's
// axis order says; geographic coordinates are degrees.
//
// Heights are not converted: missions carry them in the scene's vertical
// datum (PROJ would need geoid grids that may not be installed), so z goes
// through unchanged.
//
// Thread safety: an instance is not thread safe (it owns a PROJ context);
// create one per thread or job.
class CrsTransformer {
 public:
  // Scene coordinates to WGS84 (EPSG:4326) longitude/latitude.
  // InvalidArgument for LOCAL or an unknown CRS.
  static absl::StatusOr<std::unique_ptr<CrsTransformer>> ToWgs84(
      std::string_view source_crs);
  // Between the horizontal components of two CRSs (see
  // HorizontalCrsEquivalent), z kept. InvalidArgument for an unreadable
  // CRS, FailedPrecondition (naming both) when PROJ has no transformation.
  static absl::StatusOr<std::unique_ptr<CrsTransformer>> Horizontal(
      std::string_view source_crs, std::string_view target_crs);
  ~CrsTransformer();
  CrsTransformer(const CrsTransformer&) = delete;
  CrsTransformer& operator=(const CrsTransformer&) = delete;

  // `p` in the source CRS (easting, northing, height; metres for projected
  // CRSs), only for a ToWgs84 transformer. InvalidArgument if PROJ cannot
  // transform it.
  absl::StatusOr<Geodetic> Forward(const Eigen::Vector3d& p) const;

  // `p` in the source CRS to the target CRS (x east/longitude, y
  // north/latitude, z unchanged). InvalidArgument if PROJ cannot transform
  // it (outside the projection's domain).
  absl::StatusOr<Eigen::Vector3d> Transform(const Eigen::Vector3d& p) const;

 private:
  struct Impl;
  explicit CrsTransformer(std::unique_ptr<Impl> impl);
  std::unique_ptr<Impl> impl_;
};

}  // namespace vantage::geo
