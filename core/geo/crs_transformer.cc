#include "core/geo/crs_transformer.h"

#include <proj.h>

#include <cmath>
#include <numbers>

#include "core/common/strings.h"

namespace vantage::geo {

namespace {

constexpr double kDegToRad = std::numbers::pi / 180.0;

struct ContextDeleter {
  void operator()(PJ_CONTEXT* c) const { proj_context_destroy(c); }
};
struct PjDeleter {
  void operator()(PJ* p) const { proj_destroy(p); }
};
using ContextPtr = std::unique_ptr<PJ_CONTEXT, ContextDeleter>;
using PjPtr = std::unique_ptr<PJ, PjDeleter>;

absl::Status CheckEpsgSyntax(std::string_view crs) {
  if (!StartsWithIgnoreCase(crs, "EPSG:")) {
    return absl::InvalidArgumentError(
        StrCat("CRS '", crs, "' must be EPSG:<code> or LOCAL"));
  }
  const std::optional<int64_t> code = ParseInt(crs.substr(5));
  if (!code || *code <= 0) {
    return absl::InvalidArgumentError(
        StrCat("CRS '", crs, "' has no numeric EPSG code"));
  }
  return absl::OkStatus();
}

ContextPtr NewContext() {
  ContextPtr ctx(proj_context_create());
  // Never reach for grids on the network; the service runs offline.
  proj_context_set_enable_network(ctx.get(), 0);
  // Keep PROJ's diagnostics out of our logs; we report errors ourselves.
  proj_log_level(ctx.get(), PJ_LOG_NONE);
  return ctx;
}

}  // namespace

bool IsLocalCrs(std::string_view crs) { return EqualsIgnoreCase(crs, "LOCAL"); }

absl::Status ValidateCrs(std::string_view crs) {
  if (IsLocalCrs(crs)) return absl::OkStatus();
  if (absl::Status s = CheckEpsgSyntax(crs); !s.ok()) return s;
  ContextPtr ctx = NewContext();
  const std::string def = ToUpper(crs);
  PjPtr pj(proj_create(ctx.get(), def.c_str()));
  if (!pj) {
    return absl::InvalidArgumentError(
        StrCat("unknown CRS '", crs, "' (not in the PROJ database)"));
  }
  if (!proj_is_crs(pj.get())) {
    return absl::InvalidArgumentError(StrCat("'", crs, "' is not a CRS"));
  }
  return absl::OkStatus();
}

struct CrsTransformer::Impl {
  ContextPtr ctx;
  PjPtr transform;
};

CrsTransformer::CrsTransformer(std::unique_ptr<Impl> impl)
    : impl_(std::move(impl)) {}
CrsTransformer::~CrsTransformer() = default;

absl::StatusOr<std::unique_ptr<CrsTransformer>> CrsTransformer::ToWgs84(
    std::string_view source_crs) {
  if (IsLocalCrs(source_crs)) {
    return absl::InvalidArgumentError("a LOCAL CRS has no WGS84 equivalent");
  }
  if (absl::Status s = ValidateCrs(source_crs); !s.ok()) return s;
  auto impl = std::make_unique<Impl>();
  impl->ctx = NewContext();
  const std::string src = ToUpper(source_crs);
  PjPtr raw(proj_create_crs_to_crs(impl->ctx.get(), src.c_str(), "EPSG:4326",
                                   nullptr));
  if (!raw) {
    return absl::InvalidArgumentError(StrCat("PROJ has no transformation from ",
                                             source_crs, " to EPSG:4326"));
  }
  // Longitude first, latitude second, whatever the CRS axis order says.
  impl->transform.reset(
      proj_normalize_for_visualization(impl->ctx.get(), raw.get()));
  if (!impl->transform) {
    return absl::InternalError("proj_normalize_for_visualization failed");
  }
  return std::unique_ptr<CrsTransformer>(new CrsTransformer(std::move(impl)));
}

absl::StatusOr<Geodetic> CrsTransformer::Forward(
    const Eigen::Vector3d& p) const {
  PJ_COORD in = proj_coord(p.x(), p.y(), p.z(), 0);
  PJ_COORD out = proj_trans(impl_->transform.get(), PJ_FWD, in);
  const double lon = out.xyzt.x;
  const double lat = out.xyzt.y;
  if (!std::isfinite(lon) || !std::isfinite(lat) || std::abs(lat) > 90.0) {
    return absl::InvalidArgumentError(
        StrCat("cannot convert (", p.x(), ", ", p.y(), ") to WGS84"));
  }
  return Geodetic{lat * kDegToRad, lon * kDegToRad};
}

}  // namespace vantage::geo
