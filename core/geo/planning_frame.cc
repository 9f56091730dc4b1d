#include "core/geo/planning_frame.h"

#include "core/common/status_macros.h"
#include "core/common/strings.h"

namespace vantage::geo {

namespace {

std::string Upper(std::string s) {
  for (char& c : s)
    c = static_cast<char>(std::toupper(static_cast<unsigned char>(c)));
  return s;
}

// The vertical reference of a geographic scene CRS to keep after the
// horizontal reprojection: the vertical code of an "EPSG:h+v" compound, or
// EPSG:4979 for 3D geographic (ellipsoidal heights); "" for a 2D CRS
// (heights of unknown reference, e.g. relative to takeoff).
std::string KeptVertical(const std::string& scene_crs) {
  const std::string u = Upper(scene_crs);
  if (u.rfind("EPSG:", 0) == 0) {
    const size_t plus = u.find('+');
    if (plus != std::string::npos) return StrCat("EPSG:", u.substr(plus + 1));
    if (u == "EPSG:4979" || u == "EPSG:4937" || u == "EPSG:7912")
      return "EPSG:4979";
  }
  return "";
}

}  // namespace

absl::StatusOr<Eigen::Vector3d> PlanningFrame::ToPlanning(
    const Eigen::Vector3d& p) const {
  if (!to_planning) return p;
  return to_planning->Transform(p);
}

absl::StatusOr<PlanningFrame> PlanningFrameFor(
    const std::string& scene_crs, std::span<const Eigen::Vector3d> positions) {
  PlanningFrame f;
  f.scene_crs = scene_crs;
  f.crs = scene_crs;
  if (IsLocalCrs(scene_crs)) return f;
  ASSIGN_OR_RETURN(const bool geographic, IsGeographicCrs(scene_crs));
  std::string stated_vertical;
  if (geographic) {
    if (positions.empty())
      return absl::InvalidArgumentError(
          "a geographic scene needs positions to choose its UTM zone");
    Eigen::Vector3d c = Eigen::Vector3d::Zero();
    for (const auto& p : positions) c += p;
    c /= static_cast<double>(positions.size());
    ASSIGN_OR_RETURN(f.crs, UtmCrsFor(c.x(), c.y()));
    f.reprojected = true;
    ASSIGN_OR_RETURN(f.to_planning,
                     CrsTransformer::Horizontal(scene_crs, f.crs));
    stated_vertical = KeptVertical(scene_crs);
  }
  ASSIGN_OR_RETURN(f.to_wgs84, CrsTransformer::ToWgs84(f.crs));
  ASSIGN_OR_RETURN(f.heights, HeightConverter::Create(f.crs, stated_vertical));
  ASSIGN_OR_RETURN(f.grid_north, GridNorth::Create(f.crs));
  return f;
}

}  // namespace vantage::geo
