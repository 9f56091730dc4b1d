#pragma once

#include <Eigen/Core>
#include <memory>
#include <string>
#include <string_view>

#include "absl/status/statusor.h"

namespace vantage::geo {

// "LOCAL" (any case) names an engineering frame with no geodetic reference.
bool IsLocalCrs(std::string_view crs);

// OK for "LOCAL" and for any "EPSG:<code>" that PROJ knows as a CRS (checked
// against the PROJ database shipped in proj-data; no network).
absl::Status ValidateCrs(std::string_view crs);

struct Geodetic {
  double latitude_rad = 0;
  double longitude_rad = 0;
};

// Converts scene coordinates to WGS84 (EPSG:4326) latitude/longitude with
// PROJ. Heights are not converted: missions carry them in the scene's
// vertical datum (PROJ would need geoid grids that may not be installed).
//
// Thread safety: an instance is not thread safe (it owns a PROJ context);
// create one per thread or job.
class CrsTransformer {
 public:
  // InvalidArgument for LOCAL or an unknown CRS.
  static absl::StatusOr<std::unique_ptr<CrsTransformer>> ToWgs84(
      std::string_view source_crs);
  ~CrsTransformer();
  CrsTransformer(const CrsTransformer&) = delete;
  CrsTransformer& operator=(const CrsTransformer&) = delete;

  // `p` in the source CRS (easting, northing, height; metres for projected
  // CRSs). InvalidArgument if PROJ cannot transform it.
  absl::StatusOr<Geodetic> Forward(const Eigen::Vector3d& p) const;

 private:
  struct Impl;
  explicit CrsTransformer(std::unique_ptr<Impl> impl);
  std::unique_ptr<Impl> impl_;
};

}  // namespace vantage::geo
