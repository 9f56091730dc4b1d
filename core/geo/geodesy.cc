#include "core/geo/geodesy.h"

#include <proj.h>
// proj_create_compound_crs (stable since PROJ 6, still in this header).
#include <proj_experimental.h>

#include <cmath>
#include <numbers>

#include "core/common/status_macros.h"
#include "core/common/strings.h"
#include "core/geo/crs_transformer.h"
#include "core/geo/proj_internal.h"

namespace vantage::geo {

namespace {

using proj_internal::ContextPtr;
using proj_internal::HorizontalPart;
using proj_internal::NameOf;
using proj_internal::NewContext;
using proj_internal::NewTransform;
using proj_internal::ParseCrs;
using proj_internal::PjPtr;
using proj_internal::Unbound;
using proj_internal::VerticalPart;

constexpr double kPi = std::numbers::pi;
// A north step this small (about 0.11 m) keeps the measured azimuth the
// local one (the grid's curvature over it is below 1e-9 rad) while its
// easting/northing difference is far above double rounding of metres.
constexpr double kNorthStepDeg = 1e-6;

bool IsGeographicType(PJ_TYPE t) {
  return t == PJ_TYPE_GEOGRAPHIC_2D_CRS || t == PJ_TYPE_GEOGRAPHIC_3D_CRS ||
         t == PJ_TYPE_GEOGRAPHIC_CRS || t == PJ_TYPE_GEODETIC_CRS;
}

// Number of axes of a CRS's coordinate system (0 if PROJ cannot say).
int AxisCount(PJ_CONTEXT* ctx, const PJ* crs) {
  PjPtr cs(proj_crs_get_coordinate_system(ctx, crs));
  return cs ? proj_cs_get_axis_count(ctx, cs.get()) : 0;
}

// "EPSG:5709" for an object with an EPSG id, "" otherwise.
std::string EpsgId(const PJ* pj) {
  const char* auth = proj_get_id_auth_name(pj, 0);
  const char* code = proj_get_id_code(pj, 0);
  if (!auth || !code || std::string_view(auth) != "EPSG") return "";
  return StrCat("EPSG:", code);
}

// A transformation that PROJ can do for real: with ALLOW_BALLPARK=NO it
// refuses the identity "ballpark" vertical transformation (h = H) and, with
// the network off, operations whose grids are not installed are discarded
// (proj_create_crs_to_crs's grid availability rule). Null if none remains.
PjPtr NewRealTransform(PJ_CONTEXT* ctx, const PJ* source, const PJ* target) {
  const char* const options[] = {"ALLOW_BALLPARK=NO", nullptr};
  PjPtr raw(
      proj_create_crs_to_crs_from_pj(ctx, source, target, nullptr, options));
  if (!raw) return nullptr;
  return PjPtr(proj_normalize_for_visualization(ctx, raw.get()));
}

double Wrap(double a) {
  a = std::remainder(a, 2 * kPi);
  return a <= -kPi ? a + 2 * kPi : a;
}

// EGM96 heights over WGS84 (EPSG:4326+5773) from WGS84 3D (EPSG:4979): the
// grid proj-data installs as egm96_15.gtx.
absl::StatusOr<PjPtr> NewEgm96Transform(PJ_CONTEXT* ctx) {
  ASSIGN_OR_RETURN(PjPtr wgs84_3d, ParseCrs(ctx, "EPSG:4979"));
  ASSIGN_OR_RETURN(PjPtr egm96, ParseCrs(ctx, "EPSG:4326+5773"));
  PjPtr t = NewRealTransform(ctx, wgs84_3d.get(), egm96.get());
  if (!t) {
    return absl::FailedPreconditionError(
        "no EGM96 geoid grid installed (proj-data's egm96_15.gtx): EGM96 "
        "heights are not available");
  }
  return t;
}

absl::StatusOr<double> UndulationWith(const PJ* egm96, double lon_deg,
                                      double lat_deg) {
  const PJ_COORD out = proj_trans(const_cast<PJ*>(egm96), PJ_FWD,
                                  proj_coord(lon_deg, lat_deg, 0, 0));  // h = 0
  if (!std::isfinite(out.xyz.z)) {
    return absl::InvalidArgumentError(StrCat(
        "no EGM96 undulation at lon ", lon_deg, ", lat ", lat_deg, " deg"));
  }
  return -out.xyz.z;  // H = h - N with h = 0
}

}  // namespace

absl::StatusOr<std::string> UtmCrsFor(double lon_deg, double lat_deg) {
  if (!std::isfinite(lon_deg) || !std::isfinite(lat_deg)) {
    return absl::InvalidArgumentError("longitude/latitude must be finite");
  }
  // UTM is defined from 80 S to 84 N (polar areas use UPS, EPSG:5041/5042).
  if (lat_deg < -80 || lat_deg > 84) {
    return absl::InvalidArgumentError(
        StrCat("latitude ", lat_deg,
               " deg is outside UTM's 80 S .. 84 N: no UTM zone for a scene "
               "there (polar stereographic is not supported)"));
  }
  double lon = std::remainder(lon_deg, 360.0);  // [-180, 180]
  if (lon >= 180) lon -= 360;
  int zone = static_cast<int>(std::floor((lon + 180) / 6)) + 1;
  zone = std::clamp(zone, 1, 60);
  return StrCat("EPSG:", lat_deg >= 0 ? 32600 + zone : 32700 + zone);
}

absl::StatusOr<bool> IsGeographicCrs(std::string_view crs) {
  ContextPtr ctx = NewContext();
  ASSIGN_OR_RETURN(PjPtr pj, ParseCrs(ctx.get(), crs));
  const PjPtr h = HorizontalPart(ctx.get(), std::move(pj));
  return IsGeographicType(proj_get_type(h.get()));
}

struct GridNorth::Impl {
  ContextPtr ctx;
  bool geographic = false;
  PjPtr to_geog;  // CRS -> its geographic base (lon/lat degrees)
};

GridNorth::GridNorth(std::unique_ptr<Impl> impl) : impl_(std::move(impl)) {}
GridNorth::~GridNorth() = default;

absl::StatusOr<std::unique_ptr<GridNorth>> GridNorth::Create(
    std::string_view crs) {
  auto impl = std::make_unique<Impl>();
  impl->ctx = NewContext();
  PJ_CONTEXT* ctx = impl->ctx.get();
  ASSIGN_OR_RETURN(PjPtr pj, ParseCrs(ctx, crs));
  PjPtr h = HorizontalPart(ctx, std::move(pj));
  if (IsGeographicType(proj_get_type(h.get()))) {
    impl->geographic = true;
  } else {
    // The projection's own geographic CRS: true north is the direction of
    // its meridians (a datum shift to WGS84 would not rotate them by any
    // measurable amount, but it is not needed either).
    PjPtr base(proj_crs_get_geodetic_crs(ctx, h.get()));
    if (!base) {
      return absl::FailedPreconditionError(
          StrCat("CRS '", NameOf(h.get()), "' has no geographic base CRS"));
    }
    impl->to_geog = NewTransform(ctx, h.get(), base.get());
    if (!impl->to_geog) {
      return absl::FailedPreconditionError(
          StrCat("PROJ cannot relate '", NameOf(h.get()), "' to its base CRS"));
    }
  }
  return std::unique_ptr<GridNorth>(new GridNorth(std::move(impl)));
}

absl::StatusOr<double> GridNorth::ConvergenceRad(
    const Eigen::Vector3d& p) const {
  if (impl_->geographic) return 0.0;
  PJ* t = impl_->to_geog.get();
  const PJ_COORD geog = proj_trans(t, PJ_FWD, proj_coord(p.x(), p.y(), 0, 0));
  if (!std::isfinite(geog.xy.x) || !std::isfinite(geog.xy.y) ||
      std::abs(geog.xy.y) > 90) {
    return absl::InvalidArgumentError(StrCat(
        "(", p.x(), ", ", p.y(), ") is outside the projection's domain"));
  }
  // Step south near the north pole so the step stays on the meridian.
  const double step =
      geog.xy.y + kNorthStepDeg > 90 ? -kNorthStepDeg : kNorthStepDeg;
  const PJ_COORD a = proj_trans(t, PJ_INV, geog);
  const PJ_COORD b =
      proj_trans(t, PJ_INV, proj_coord(geog.xy.x, geog.xy.y + step, 0, 0));
  if (!std::isfinite(a.xy.x) || !std::isfinite(b.xy.x)) {
    return absl::InvalidArgumentError(StrCat(
        "(", p.x(), ", ", p.y(), ") is outside the projection's domain"));
  }
  double dx = b.xy.x - a.xy.x, dy = b.xy.y - a.xy.y;
  if (step < 0) dx = -dx, dy = -dy;
  // Grid azimuth of true north, clockwise from grid north; the convergence
  // (true north -> grid north, clockwise) is its negative.
  const double north_azimuth = std::atan2(dx, dy);
  return Wrap(-north_azimuth);
}

absl::StatusOr<double> Egm96UndulationM(double lon_deg, double lat_deg) {
  ContextPtr ctx = NewContext();
  ASSIGN_OR_RETURN(PjPtr t, NewEgm96Transform(ctx.get()));
  return UndulationWith(t.get(), lon_deg, lat_deg);
}

struct HeightConverter::Impl {
  enum class Kind { kUnknown, kGravity, kEllipsoidal };
  ContextPtr ctx;
  Kind kind = Kind::kUnknown;
  PjPtr to_wgs84;        // scene horizontal -> EPSG:4326 lon/lat
  PjPtr egm96;           // EPSG:4979 -> EPSG:4326+5773 (null: no grid)
  PjPtr to_ellipsoidal;  // scene (with its vertical) -> EPSG:4979, real
  std::string amsl_datum;
  std::string ellipsoidal_method;
  std::string limitation;
};

HeightConverter::HeightConverter(std::unique_ptr<Impl> impl)
    : impl_(std::move(impl)) {}
HeightConverter::~HeightConverter() = default;

const std::string& HeightConverter::amsl_datum() const {
  return impl_->amsl_datum;
}
const std::string& HeightConverter::ellipsoidal_method() const {
  return impl_->ellipsoidal_method;
}
const std::string& HeightConverter::limitation() const {
  return impl_->limitation;
}

absl::StatusOr<std::unique_ptr<HeightConverter>> HeightConverter::Create(
    std::string_view scene_crs, std::string_view stated_vertical) {
  using Kind = Impl::Kind;
  auto impl = std::make_unique<Impl>();
  impl->ctx = NewContext();
  PJ_CONTEXT* ctx = impl->ctx.get();
  ASSIGN_OR_RETURN(PjPtr scene, ParseCrs(ctx, scene_crs));
  scene = Unbound(ctx, std::move(scene));
  PjPtr horizontal = HorizontalPart(ctx, PjPtr(proj_clone(ctx, scene.get())));
  PjPtr vertical = VerticalPart(ctx, PjPtr(proj_clone(ctx, scene.get())));
  const PJ_TYPE htype = proj_get_type(horizontal.get());
  // Ellipsoidal heights: a 3D geographic CRS, or a 3D projected CRS (whose
  // base is 3D geographic).
  bool ellipsoidal =
      !vertical && AxisCount(ctx, horizontal.get()) == 3 &&
      (htype == PJ_TYPE_GEOGRAPHIC_3D_CRS || htype == PJ_TYPE_PROJECTED_CRS);

  if (!stated_vertical.empty()) {
    ASSIGN_OR_RETURN(PjPtr stated, ParseCrs(ctx, stated_vertical));
    stated = Unbound(ctx, std::move(stated));
    const PJ_TYPE st = proj_get_type(stated.get());
    if (st == PJ_TYPE_VERTICAL_CRS) {
      if (vertical &&
          !proj_is_equivalent_to_with_ctx(ctx, vertical.get(), stated.get(),
                                          PJ_COMP_EQUIVALENT)) {
        return absl::InvalidArgumentError(
            StrCat("stated heights' reference ", NameOf(stated.get()),
                   " contradicts the scene CRS's vertical datum ",
                   NameOf(vertical.get())));
      }
      if (ellipsoidal) {
        return absl::InvalidArgumentError(
            StrCat("the scene CRS has ellipsoidal heights; stated reference ",
                   NameOf(stated.get()), " contradicts it"));
      }
      vertical = std::move(stated);
    } else if (st == PJ_TYPE_GEOGRAPHIC_3D_CRS &&
               EpsgId(stated.get()) == "EPSG:4979") {
      if (vertical) {
        return absl::InvalidArgumentError(
            StrCat("stated ellipsoidal heights contradict the scene CRS's "
                   "vertical datum ",
                   NameOf(vertical.get())));
      }
      ellipsoidal = true;
    } else {
      return absl::InvalidArgumentError(
          StrCat("stated heights' reference '", EscapeForLog(stated_vertical),
                 "' is neither a vertical CRS (e.g. EPSG:5709 NAP, "
                 "EPSG:5773 EGM96) nor EPSG:4979 (WGS84 ellipsoidal)"));
    }
  }

  ASSIGN_OR_RETURN(PjPtr wgs84, ParseCrs(ctx, "EPSG:4326"));
  impl->to_wgs84 = NewTransform(ctx, horizontal.get(), wgs84.get());
  if (!impl->to_wgs84) {
    return absl::FailedPreconditionError(
        StrCat("PROJ has no transformation from ", NameOf(horizontal.get()),
               " to WGS84"));
  }
  auto egm96 = NewEgm96Transform(ctx);
  if (egm96.ok()) impl->egm96 = std::move(*egm96);
  const std::string no_grid =
      "no EGM96 geoid grid (proj-data egm96_15.gtx) installed";

  if (vertical) {
    impl->kind = Kind::kGravity;
    const std::string id = EpsgId(vertical.get());
    const std::string name = NameOf(vertical.get());
    const std::string named = id.empty() ? name : StrCat(name, " (", id, ")");
    if (id == "EPSG:5773") {
      impl->amsl_datum = StrCat(named, ": the EGM96 geoid");
    } else {
      // Gravity-related heights are heights above a realisation of mean
      // sea level (NAP: Amsterdam mean high water of 1684, within a few
      // decimetres of the geoid); no grid relates them to EGM96 here.
      impl->amsl_datum = StrCat(named, " taken as mean sea level");
    }
    // Ellipsoidal heights: PROJ's own transformation when it has a real
    // one, i.e. the datum's geoid grid is installed.
    PjPtr compound(proj_create_compound_crs(ctx, "scene", horizontal.get(),
                                            vertical.get()));
    ASSIGN_OR_RETURN(PjPtr wgs84_3d, ParseCrs(ctx, "EPSG:4979"));
    if (compound) {
      impl->to_ellipsoidal =
          NewRealTransform(ctx, compound.get(), wgs84_3d.get());
    }
    if (impl->to_ellipsoidal) {
      const char* op = proj_get_name(impl->to_ellipsoidal.get());
      impl->ellipsoidal_method =
          StrCat("PROJ: ", op ? op : "transformation", " (installed grids)");
    } else if (impl->egm96) {
      impl->ellipsoidal_method = StrCat(
          "approximation: ", name,
          " height + EGM96 geoid undulation (egm96_15.gtx); proj-data has no "
          "geoid grid for ",
          name,
          ", so the datum's offset from EGM96 is an error of this "
          "height");
    } else {
      impl->limitation = StrCat(
          "ellipsoidal heights unavailable: no grid "
          "for ",
          name, " and ", no_grid);
    }
  } else if (ellipsoidal) {
    impl->kind = Kind::kEllipsoidal;
    impl->ellipsoidal_method = "the scene's own ellipsoidal heights";
    if (impl->egm96) {
      impl->amsl_datum =
          "EGM96 geoid (proj-data egm96_15.gtx): ellipsoidal height - N";
    } else {
      impl->limitation =
          StrCat("heights above mean sea level unavailable: ", no_grid);
    }
  } else {
    impl->kind = Kind::kUnknown;
    impl->limitation = StrCat(
        "the scene CRS ", NameOf(scene.get()),
        " has no vertical datum: the heights' reference is unknown (give a "
        "compound CRS such as EPSG:7415 or EPSG:4326+5773)");
  }
  return std::unique_ptr<HeightConverter>(new HeightConverter(std::move(impl)));
}

absl::StatusOr<ReferenceHeights> HeightConverter::Convert(
    const Eigen::Vector3d& p) const {
  using Kind = Impl::Kind;
  ReferenceHeights out;
  if (impl_->kind == Kind::kUnknown) return out;
  const auto fail = [&] {
    return absl::InvalidArgumentError(StrCat("cannot convert the height of (",
                                             p.x(), ", ", p.y(), ", ", p.z(),
                                             ")"));
  };
  const PJ_COORD ll =
      proj_trans(impl_->to_wgs84.get(), PJ_FWD, proj_coord(p.x(), p.y(), 0, 0));
  if (!std::isfinite(ll.xy.x) || !std::isfinite(ll.xy.y)) return fail();
  if (impl_->kind == Kind::kGravity) {
    out.amsl_m = p.z();
    if (impl_->to_ellipsoidal) {
      const PJ_COORD e = proj_trans(impl_->to_ellipsoidal.get(), PJ_FWD,
                                    proj_coord(p.x(), p.y(), p.z(), 0));
      if (!std::isfinite(e.xyz.z)) return fail();
      out.ellipsoidal_m = e.xyz.z;
    } else if (impl_->egm96) {
      ASSIGN_OR_RETURN(const double n,
                       UndulationWith(impl_->egm96.get(), ll.xy.x, ll.xy.y));
      out.ellipsoidal_m = p.z() + n;
    }
  } else {
    out.ellipsoidal_m = p.z();
    if (impl_->egm96) {
      ASSIGN_OR_RETURN(const double n,
                       UndulationWith(impl_->egm96.get(), ll.xy.x, ll.xy.y));
      out.amsl_m = p.z() - n;
    }
  }
  return out;
}

}  // namespace vantage::geo
