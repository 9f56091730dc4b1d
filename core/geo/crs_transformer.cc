#include "core/geo/crs_transformer.h"

#include <proj.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <numbers>

#include "core/common/status_macros.h"
#include "core/common/strings.h"
#include "core/geo/proj_internal.h"

namespace vantage::geo {

namespace {

constexpr double kDegToRad = std::numbers::pi / 180.0;
// IUGG mean Earth radius (R1); the 1 m decision needs no ellipsoid.
constexpr double kEarthRadiusM = 6371008.8;

absl::Status CheckEpsgSyntax(std::string_view crs) {
  if (!StartsWithIgnoreCase(crs, "EPSG:")) {
    return absl::InvalidArgumentError(
        StrCat("CRS '", crs, "' must be EPSG:<code> or LOCAL"));
  }
  // "EPSG:<code>" or a compound "EPSG:<horizontal>+<vertical>" (PROJ's
  // syntax, e.g. EPSG:4326+5773 for EGM96 heights over WGS84).
  std::string_view codes = crs.substr(5);
  const size_t plus = codes.find('+');
  for (std::string_view part :
       {codes.substr(0, plus), plus == std::string_view::npos
                                   ? std::string_view("1")
                                   : codes.substr(plus + 1)}) {
    const std::optional<int64_t> code = ParseInt(part);
    if (!code || *code <= 0) {
      return absl::InvalidArgumentError(
          StrCat("CRS '", crs, "' has no numeric EPSG code"));
    }
  }
  return absl::OkStatus();
}

}  // namespace

namespace proj_internal {

ContextPtr NewContext() {
  ContextPtr ctx(proj_context_create());
  // Never reach for grids on the network; the service runs offline.
  proj_context_set_enable_network(ctx.get(), 0);
  // Keep PROJ's diagnostics out of our logs; we report errors ourselves.
  proj_log_level(ctx.get(), PJ_LOG_NONE);
  return ctx;
}

}  // namespace proj_internal

namespace {

// A short, log-safe rendering of a definition for messages.
std::string Quote(std::string_view crs) {
  return StrCat("'", EscapeForLog(crs, 80), "'");
}

bool IsEpsgSyntax(std::string_view crs) {
  return StartsWithIgnoreCase(crs, "EPSG:");
}

}  // namespace

namespace proj_internal {

// A CRS object from "EPSG:<code>" or a WKT/PROJJSON text.
absl::StatusOr<PjPtr> ParseCrs(PJ_CONTEXT* ctx, std::string_view crs) {
  if (IsLocalCrs(crs)) {
    return absl::InvalidArgumentError("a LOCAL CRS has no geodetic meaning");
  }
  if (IsEpsgSyntax(crs)) RETURN_IF_ERROR(CheckEpsgSyntax(crs));
  // LAS WKT VLRs are often NUL padded; PROJ wants the text alone.
  std::string def(crs.substr(0, crs.find('\0')));
  if (IsEpsgSyntax(def)) def = ToUpper(def);
  PjPtr pj(proj_create(ctx, def.c_str()));
  if (!pj) {
    return absl::InvalidArgumentError(
        StrCat("unknown CRS ", Quote(crs), " (PROJ cannot read it)"));
  }
  if (!proj_is_crs(pj.get())) {
    return absl::InvalidArgumentError(StrCat(Quote(crs), " is not a CRS"));
  }
  return pj;
}

// The CRS without a WKT1 TOWGS84 binding: ESRI/OGC WKT1 in LAS files often
// carries TOWGS84[0,0,0,0,0,0,0], which would make PROJ go through WGS84
// instead of the datum's own transformations.
PjPtr Unbound(PJ_CONTEXT* ctx, PjPtr pj) {
  if (proj_get_type(pj.get()) == PJ_TYPE_BOUND_CRS) {
    PjPtr base(proj_get_source_crs(ctx, pj.get()));
    if (base) return base;
  }
  return pj;
}

// The horizontal component: the first of a compound CRS, unbound.
PjPtr HorizontalPart(PJ_CONTEXT* ctx, PjPtr pj) {
  pj = Unbound(ctx, std::move(pj));
  if (proj_get_type(pj.get()) == PJ_TYPE_COMPOUND_CRS) {
    PjPtr h(proj_crs_get_sub_crs(ctx, pj.get(), 0));
    if (h) return Unbound(ctx, std::move(h));
  }
  return pj;
}

// The vertical component, or null.
PjPtr VerticalPart(PJ_CONTEXT* ctx, PjPtr pj) {
  pj = Unbound(ctx, std::move(pj));
  if (proj_get_type(pj.get()) == PJ_TYPE_VERTICAL_CRS) return pj;
  if (proj_get_type(pj.get()) != PJ_TYPE_COMPOUND_CRS) return nullptr;
  PjPtr v(proj_crs_get_sub_crs(ctx, pj.get(), 1));
  if (!v) return nullptr;
  v = Unbound(ctx, std::move(v));
  if (proj_get_type(v.get()) != PJ_TYPE_VERTICAL_CRS) return nullptr;
  return v;
}

// A transformation between two CRS objects, axis order normalised to
// east/north (lon/lat); null if PROJ has none.
PjPtr NewTransform(PJ_CONTEXT* ctx, const PJ* source, const PJ* target) {
  PjPtr raw(
      proj_create_crs_to_crs_from_pj(ctx, source, target, nullptr, nullptr));
  if (!raw) return nullptr;
  return PjPtr(proj_normalize_for_visualization(ctx, raw.get()));
}

// A WKT's name is whatever the file wrote: bounded for messages (at a
// UTF-8 character boundary).
std::string NameOf(const PJ* pj) {
  const char* n = proj_get_name(pj);
  if (!n) return "unnamed";
  std::string name(n);
  constexpr size_t kMax = 120;
  if (name.size() <= kMax) return name;
  size_t cut = kMax;
  while (cut > 0 && (static_cast<unsigned char>(name[cut]) & 0xC0) == 0x80)
    --cut;
  return name.substr(0, cut) + "...";
}

}  // namespace proj_internal

using proj_internal::ContextPtr;
using proj_internal::HorizontalPart;
using proj_internal::NameOf;
using proj_internal::NewContext;
using proj_internal::NewTransform;
using proj_internal::ParseCrs;
using proj_internal::PjPtr;
using proj_internal::Unbound;
using proj_internal::VerticalPart;

namespace {

double HaversineM(double lon1, double lat1, double lon2, double lat2) {
  const double p1 = lat1 * kDegToRad, p2 = lat2 * kDegToRad;
  const double dp = p2 - p1, dl = (lon2 - lon1) * kDegToRad;
  const double a =
      std::sin(dp / 2) * std::sin(dp / 2) +
      std::cos(p1) * std::cos(p2) * std::sin(dl / 2) * std::sin(dl / 2);
  return 2 * kEarthRadiusM * std::asin(std::min(1.0, std::sqrt(a)));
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

std::string DescribeCrs(std::string_view crs) {
  if (IsLocalCrs(crs)) return "LOCAL";
  ContextPtr ctx = NewContext();
  auto pj = ParseCrs(ctx.get(), crs);
  if (!pj.ok()) return Quote(crs);
  if (IsEpsgSyntax(crs)) {
    return StrCat(ToUpper(crs), " (", NameOf(pj->get()), ")");
  }
  std::string out = StrCat("WKT '", NameOf(pj->get()), "'");
  // proj_identify rates candidates 0-100; 100 means PROJ found the
  // database entry equivalent (not just similarly named).
  PjPtr unbound = Unbound(ctx.get(), std::move(*pj));
  int* confidence = nullptr;
  PJ_OBJ_LIST* list =
      proj_identify(ctx.get(), unbound.get(), "EPSG", nullptr, &confidence);
  if (list) {
    if (proj_list_get_count(list) > 0 && confidence && confidence[0] == 100) {
      PjPtr best(proj_list_get(ctx.get(), list, 0));
      const char* code = best ? proj_get_id_code(best.get(), 0) : nullptr;
      if (code) out += StrCat(" (= EPSG:", code, ")");
    }
    proj_list_destroy(list);
  }
  proj_int_list_destroy(confidence);
  return out;
}

absl::StatusOr<bool> HorizontalCrsEquivalent(std::string_view a,
                                             std::string_view b) {
  if (IsLocalCrs(a) || IsLocalCrs(b)) return IsLocalCrs(a) && IsLocalCrs(b);
  ContextPtr ctx = NewContext();
  ASSIGN_OR_RETURN(PjPtr pa, ParseCrs(ctx.get(), a));
  ASSIGN_OR_RETURN(PjPtr pb, ParseCrs(ctx.get(), b));
  const PjPtr ha = HorizontalPart(ctx.get(), std::move(pa));
  const PjPtr hb = HorizontalPart(ctx.get(), std::move(pb));
  return proj_is_equivalent_to_with_ctx(ctx.get(), ha.get(), hb.get(),
                                        PJ_COMP_EQUIVALENT) != 0;
}

absl::StatusOr<bool> VerticalDatumsDiffer(std::string_view a,
                                          std::string_view b) {
  if (IsLocalCrs(a) || IsLocalCrs(b)) return false;
  ContextPtr ctx = NewContext();
  ASSIGN_OR_RETURN(PjPtr pa, ParseCrs(ctx.get(), a));
  ASSIGN_OR_RETURN(PjPtr pb, ParseCrs(ctx.get(), b));
  const PjPtr va = VerticalPart(ctx.get(), std::move(pa));
  const PjPtr vb = VerticalPart(ctx.get(), std::move(pb));
  if (!va || !vb) return false;
  return proj_is_equivalent_to_with_ctx(ctx.get(), va.get(), vb.get(),
                                        PJ_COMP_EQUIVALENT) == 0;
}

absl::Status CheckHorizontalTransformExists(std::string_view source,
                                            std::string_view target) {
  const auto refuse = [&] {
    return absl::FailedPreconditionError(
        StrCat("no transformation exists from ", DescribeCrs(source), " to ",
               DescribeCrs(target)));
  };
  if (IsLocalCrs(source) || IsLocalCrs(target)) {
    if (IsLocalCrs(source) && IsLocalCrs(target)) return absl::OkStatus();
    return refuse();
  }
  ContextPtr ctx = NewContext();
  ASSIGN_OR_RETURN(PjPtr ps, ParseCrs(ctx.get(), source));
  ASSIGN_OR_RETURN(PjPtr pt, ParseCrs(ctx.get(), target));
  const PjPtr hs = HorizontalPart(ctx.get(), std::move(ps));
  const PjPtr ht = HorizontalPart(ctx.get(), std::move(pt));
  if (!NewTransform(ctx.get(), hs.get(), ht.get())) return refuse();
  return absl::OkStatus();
}

absl::StatusOr<double> MaxHorizontalDisagreementM(
    std::string_view file_crs, std::string_view declared_crs,
    const std::vector<Eigen::Vector2d>& points) {
  ContextPtr ctx = NewContext();
  ASSIGN_OR_RETURN(PjPtr pf, ParseCrs(ctx.get(), file_crs));
  ASSIGN_OR_RETURN(PjPtr pd, ParseCrs(ctx.get(), declared_crs));
  ASSIGN_OR_RETURN(PjPtr wgs84, ParseCrs(ctx.get(), "EPSG:4326"));
  const PjPtr hf = HorizontalPart(ctx.get(), std::move(pf));
  const PjPtr hd = HorizontalPart(ctx.get(), std::move(pd));
  // The same CRS reads any tuple the same, even one outside its domain.
  if (proj_is_equivalent_to_with_ctx(ctx.get(), hf.get(), hd.get(),
                                     PJ_COMP_EQUIVALENT)) {
    return 0.0;
  }
  const PjPtr from_file = NewTransform(ctx.get(), hf.get(), wgs84.get());
  const PjPtr from_declared = NewTransform(ctx.get(), hd.get(), wgs84.get());
  constexpr double kInf = std::numeric_limits<double>::infinity();
  // A CRS with no way to the ground (an engineering WKT) cannot be the
  // same as one that has.
  if (!from_file || !from_declared) return kInf;
  double worst = 0;
  for (const auto& p : points) {
    const PJ_COORD in = proj_coord(p.x(), p.y(), 0, 0);
    const PJ_COORD f = proj_trans(from_file.get(), PJ_FWD, in);
    const PJ_COORD d = proj_trans(from_declared.get(), PJ_FWD, in);
    const bool ok = std::isfinite(f.xy.x) && std::isfinite(f.xy.y) &&
                    std::isfinite(d.xy.x) && std::isfinite(d.xy.y) &&
                    std::abs(f.xy.y) <= 90 && std::abs(d.xy.y) <= 90;
    if (!ok) return kInf;
    worst = std::max(worst, HaversineM(f.xy.x, f.xy.y, d.xy.x, d.xy.y));
  }
  return worst;
}

struct CrsTransformer::Impl {
  ContextPtr ctx;
  PjPtr transform;
  bool to_wgs84 = false;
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
  impl->to_wgs84 = true;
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

absl::StatusOr<std::unique_ptr<CrsTransformer>> CrsTransformer::Horizontal(
    std::string_view source_crs, std::string_view target_crs) {
  RETURN_IF_ERROR(CheckHorizontalTransformExists(source_crs, target_crs));
  if (IsLocalCrs(source_crs)) {
    return absl::InvalidArgumentError(
        "LOCAL to LOCAL needs no transformer (the frames are the same)");
  }
  auto impl = std::make_unique<Impl>();
  impl->ctx = NewContext();
  ASSIGN_OR_RETURN(PjPtr ps, ParseCrs(impl->ctx.get(), source_crs));
  ASSIGN_OR_RETURN(PjPtr pt, ParseCrs(impl->ctx.get(), target_crs));
  const PjPtr hs = HorizontalPart(impl->ctx.get(), std::move(ps));
  const PjPtr ht = HorizontalPart(impl->ctx.get(), std::move(pt));
  impl->transform = NewTransform(impl->ctx.get(), hs.get(), ht.get());
  if (!impl->transform) {
    return absl::FailedPreconditionError(
        StrCat("no transformation exists from ", DescribeCrs(source_crs),
               " to ", DescribeCrs(target_crs)));
  }
  return std::unique_ptr<CrsTransformer>(new CrsTransformer(std::move(impl)));
}

absl::StatusOr<Geodetic> CrsTransformer::Forward(
    const Eigen::Vector3d& p) const {
  if (!impl_->to_wgs84) {
    return absl::FailedPreconditionError(
        "Forward is for WGS84 transformers; use Transform");
  }
  ASSIGN_OR_RETURN(const Eigen::Vector3d q, Transform(p));
  const double lon = q.x();
  const double lat = q.y();
  if (std::abs(lat) > 90.0) {
    return absl::InvalidArgumentError(
        StrCat("cannot convert (", p.x(), ", ", p.y(), ") to WGS84"));
  }
  return Geodetic{lat * kDegToRad, lon * kDegToRad};
}

absl::StatusOr<Eigen::Vector3d> CrsTransformer::Transform(
    const Eigen::Vector3d& p) const {
  PJ_COORD in = proj_coord(p.x(), p.y(), p.z(), 0);
  PJ_COORD out = proj_trans(impl_->transform.get(), PJ_FWD, in);
  if (!std::isfinite(out.xyzt.x) || !std::isfinite(out.xyzt.y)) {
    return absl::InvalidArgumentError(StrCat("cannot transform (", p.x(), ", ",
                                             p.y(), ") to the target CRS"));
  }
  // Heights stay in the source's vertical datum (see the class comment).
  return Eigen::Vector3d(out.xyzt.x, out.xyzt.y, p.z());
}

}  // namespace vantage::geo
