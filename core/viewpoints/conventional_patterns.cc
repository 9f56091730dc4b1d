#include "core/viewpoints/conventional_patterns.h"

#include <algorithm>
#include <cmath>
#include <numbers>
#include <optional>
#include <utility>

#include "core/common/status_macros.h"
#include "core/common/strings.h"

namespace vantage::viewpoints {

namespace {

using visibility::ViewPose;

constexpr double kPi = std::numbers::pi;

std::string Fixed(double v, int digits) {
  return fmt::format("{:.{}f}", v, digits);
}

double WrapHeading(double h) {
  h = std::fmod(h, 2 * kPi);
  if (h < 0) h += 2 * kPi;
  return h;
}

// Places a station: below the safety altitude it is raised to it; while it
// is nearer than the clearance to the model (or inside it) it is moved by
// `step` along `away` (up for the grids, outwards for the rings), at most
// kMaxMoves times; nullopt when it never clears.
class Placer {
 public:
  Placer(const visibility::RayCaster& caster, double ground_z,
         const PatternParams& params)
      : caster_(caster),
        floor_z_(ground_z + params.safety_altitude_m),
        clearance_(params.clearance_m),
        step_(std::max(0.5, 0.5 * params.clearance_m)) {}

  std::optional<Eigen::Vector3d> Place(Eigen::Vector3d p,
                                       const Eigen::Vector3d& away) {
    bool moved = false;
    if (p.z() < floor_z_) {
      p.z() = floor_z_;
      moved = true;
    }
    for (int i = 0; i <= kMaxMoves; ++i) {
      if (Clear(p)) {
        moved_ += moved;
        return p;
      }
      p += step_ * away;
      moved = true;
    }
    return std::nullopt;
  }
  int moved() const { return moved_; }

 private:
  static constexpr int kMaxMoves = 200;
  bool Clear(const Eigen::Vector3d& p) const {
    if (clearance_ > 0) {
      const auto d = caster_.DistanceToSurface(p, clearance_);
      if (d) return !(*d < clearance_);
    }
    return !caster_.IsInside(p);
  }
  const visibility::RayCaster& caster_;
  double floor_z_, clearance_, step_;
  int moved_ = 0;
};

// A lawnmower grid over the plan rectangle [lo, hi]: lines along the
// longer side, `along` apart on a line and `across` between lines, centred
// on the rectangle, first station on its border (n = ceil(extent /
// spacing) + 1 per direction).
struct Grid {
  Eigen::Vector2d start = Eigen::Vector2d::Zero();  // first station
  Eigen::Vector2d dir_along = Eigen::Vector2d::UnitX();
  Eigen::Vector2d dir_across = Eigen::Vector2d::UnitY();
  double along = 1, across = 1;
  int64_t n_along = 1, n_across = 1;
  double line_heading = 0;  // of the first line

  int64_t stations() const { return n_along * n_across; }
  // Serpentine order: line j forwards when j is even, backwards when odd.
  Eigen::Vector2d At(int64_t j, int64_t i) const {
    const int64_t k = j % 2 == 0 ? i : n_along - 1 - i;
    return start + static_cast<double>(k) * along * dir_along +
           static_cast<double>(j) * across * dir_across;
  }
  double HeadingOfLine(int64_t j) const {
    return WrapHeading(line_heading + (j % 2 == 0 ? 0 : kPi));
  }
};

Grid MakeGrid(const Eigen::Vector2d& lo, const Eigen::Vector2d& hi,
              double along, double across) {
  Grid g;
  const Eigen::Vector2d ext = hi - lo, mid = 0.5 * (lo + hi);
  const bool along_x = ext.x() >= ext.y();
  g.dir_along = along_x ? Eigen::Vector2d::UnitX() : Eigen::Vector2d::UnitY();
  g.dir_across = along_x ? Eigen::Vector2d::UnitY() : Eigen::Vector2d::UnitX();
  g.line_heading = along_x ? 0.5 * kPi : 0.0;  // east or north
  g.along = along;
  g.across = across;
  const double ea = along_x ? ext.x() : ext.y();
  const double ec = along_x ? ext.y() : ext.x();
  g.n_along = static_cast<int64_t>(std::ceil(ea / along - 1e-9)) + 1;
  g.n_across = static_cast<int64_t>(std::ceil(ec / across - 1e-9)) + 1;
  g.start = mid -
            0.5 * static_cast<double>(g.n_along - 1) * along * g.dir_along -
            0.5 * static_cast<double>(g.n_across - 1) * across * g.dir_across;
  return g;
}

struct ModelBox {
  Eigen::Vector3d lo, hi;
};

// The convex hull of the plan (Andrew's monotone chain), counter-clockwise,
// without repeated points. O(n log n).
std::vector<Eigen::Vector2d> PlanHull(const geometry::TriangleMesh& model) {
  std::vector<Eigen::Vector2d> pts;
  pts.reserve(model.vertices.size());
  for (const auto& v : model.vertices) pts.emplace_back(v.x(), v.y());
  std::sort(pts.begin(), pts.end(), [](const auto& a, const auto& b) {
    return a.x() < b.x() || (a.x() == b.x() && a.y() < b.y());
  });
  pts.erase(std::unique(pts.begin(), pts.end()), pts.end());
  if (pts.size() < 3) return pts;
  auto cross = [](const Eigen::Vector2d& o, const Eigen::Vector2d& a,
                  const Eigen::Vector2d& b) {
    return (a - o).x() * (b - o).y() - (a - o).y() * (b - o).x();
  };
  std::vector<Eigen::Vector2d> h(2 * pts.size());
  size_t k = 0;
  for (size_t i = 0; i < pts.size(); ++i) {
    while (k >= 2 && cross(h[k - 2], h[k - 1], pts[i]) <= 0) --k;
    h[k++] = pts[i];
  }
  for (size_t i = pts.size() - 1, t = k + 1; i-- > 0;) {
    while (k >= t && cross(h[k - 2], h[k - 1], pts[i]) <= 0) --k;
    h[k++] = pts[i];
  }
  h.resize(k - 1);
  return h;
}

// A point of the ring at horizontal distance r around the hull (its
// Minkowski sum with a disc: the hull's edges pushed out by r joined by
// arcs around its corners) and the hull point it faces.
struct RingPoint {
  Eigen::Vector2d position;
  Eigen::Vector2d facing;  // nearest hull point
};

class OffsetRing {
 public:
  OffsetRing(std::vector<Eigen::Vector2d> hull, double r)
      : hull_(std::move(hull)), r_(r) {
    const size_t m = hull_.size();
    if (m == 1) {
      length_ = 2 * kPi * r_;
      return;
    }
    for (size_t i = 0; i < m; ++i) {
      const Eigen::Vector2d e = hull_[(i + 1) % m] - hull_[i];
      edge_len_.push_back(e.norm());
      normal_.push_back(Eigen::Vector2d(e.y(), -e.x()) / e.norm());  // outward
    }
    for (size_t i = 0; i < m; ++i) {
      // The arc at hull_[i + 1] turns from normal i to normal i + 1
      // counter-clockwise by the exterior angle.
      const Eigen::Vector2d& a = normal_[i];
      const Eigen::Vector2d& b = normal_[(i + 1) % m];
      double turn = std::atan2(a.x() * b.y() - a.y() * b.x(), a.dot(b));
      if (turn < 0) turn += 2 * kPi;
      arc_.push_back(turn);
      length_ += edge_len_[i] + r_ * turn;
    }
  }
  double length() const { return length_; }

  // The point at arc length s in [0, length), counter-clockwise from the
  // start of the first pushed-out edge.
  RingPoint At(double s) const {
    const size_t m = hull_.size();
    if (m == 1) {
      const double phi = s / r_;
      return {hull_[0] + r_ * Eigen::Vector2d(std::cos(phi), std::sin(phi)),
              hull_[0]};
    }
    for (size_t i = 0; i < m; ++i) {
      const Eigen::Vector2d& a = hull_[i];
      const Eigen::Vector2d& b = hull_[(i + 1) % m];
      if (s <= edge_len_[i]) {
        const Eigen::Vector2d on = a + (s / edge_len_[i]) * (b - a);
        return {on + r_ * normal_[i], on};
      }
      s -= edge_len_[i];
      const double arc_len = r_ * arc_[i];
      if (s <= arc_len || i == m - 1) {
        const double phi = std::atan2(normal_[i].y(), normal_[i].x()) +
                           std::min(s, arc_len) / r_;
        return {b + r_ * Eigen::Vector2d(std::cos(phi), std::sin(phi)), b};
      }
      s -= arc_len;
    }
    return {hull_[0] + r_ * normal_[0], hull_[0]};  // not reached
  }

 private:
  std::vector<Eigen::Vector2d> hull_;
  double r_;
  std::vector<double> edge_len_, arc_;
  std::vector<Eigen::Vector2d> normal_;
  double length_ = 0;
};

absl::Status Validate(const geometry::TriangleMesh& model, double ground_z,
                      const CameraModel& camera, const PatternParams& p) {
  if (model.triangles.empty() || model.vertices.empty())
    return absl::InvalidArgumentError("conventional pattern: empty model");
  for (const auto& v : model.vertices) {
    if (!v.allFinite())
      return absl::InvalidArgumentError(
          "conventional pattern: model has a non-finite vertex");
  }
  RETURN_IF_ERROR(camera.Validate());
  auto bad = [](const char* what) {
    return absl::InvalidArgumentError(
        StrCat("conventional pattern: bad ", what));
  };
  if (!(p.gsd_m > 0) || !std::isfinite(p.gsd_m)) return bad("gsd_m");
  if (!(p.forward_overlap >= 0 && p.forward_overlap <= 0.99))
    return bad("forward_overlap (0..0.99)");
  if (!(p.side_overlap >= 0 && p.side_overlap <= 0.99))
    return bad("side_overlap (0..0.99)");
  if (!(p.oblique_pitch_rad > -0.5 * kPi + 1e-6 && p.oblique_pitch_rad < -1e-6))
    return bad("oblique_pitch_rad (strictly between -90 and 0 deg)");
  if (!(p.orbit_pitch_rad > -0.5 * kPi + 1e-6 && p.orbit_pitch_rad <= 0))
    return bad("orbit_pitch_rad (above -90, at most 0 deg)");
  if (!(p.safety_altitude_m >= 0) || !std::isfinite(p.safety_altitude_m))
    return bad("safety_altitude_m");
  if (!(p.clearance_m >= 0) || !std::isfinite(p.clearance_m))
    return bad("clearance_m");
  if (!std::isfinite(ground_z)) return bad("ground_z");
  return absl::OkStatus();
}

absl::Status TooMany(int64_t n, size_t max) {
  return absl::InvalidArgumentError(StrCat("conventional pattern: ", n,
                                           " images exceed max_images ", max,
                                           " (coarser gsd_m or less overlap)"));
}

// Appends a nadir (and, with `oblique_pitch`, four obliques at headings
// 0/90/180/270 deg) per grid station, in serpentine order.
void FlyGrid(const Grid& g, double z, std::optional<double> oblique_pitch,
             Placer* placer, Pattern* out) {
  for (int64_t j = 0; j < g.n_across; ++j) {
    for (int64_t i = 0; i < g.n_along; ++i) {
      const Eigen::Vector2d xy = g.At(j, i);
      const auto p =
          placer->Place({xy.x(), xy.y(), z}, Eigen::Vector3d::UnitZ());
      if (!p) {
        ++out->removed;
        continue;
      }
      out->views.push_back({*p, g.HeadingOfLine(j), -0.5 * kPi});
      if (!oblique_pitch) continue;
      for (int k = 0; k < 4; ++k)
        out->views.push_back({*p, 0.5 * kPi * k, *oblique_pitch});
    }
  }
}

}  // namespace

const char* PatternKindName(PatternKind k) {
  switch (k) {
    case PatternKind::kNadirGrid:
      return "nadir_grid";
    case PatternKind::kObliqueFiveDirection:
      return "oblique_five_direction";
    case PatternKind::kOrbitRings:
      return "orbit_rings";
  }
  return "unknown";
}

absl::StatusOr<Pattern> ConventionalPattern(PatternKind kind,
                                            const geometry::TriangleMesh& model,
                                            const visibility::RayCaster& caster,
                                            double ground_z,
                                            const CameraModel& camera,
                                            const PatternParams& params) {
  RETURN_IF_ERROR(Validate(model, ground_z, camera, params));
  ModelBox box{model.vertices[0], model.vertices[0]};
  for (const auto& v : model.vertices) {
    box.lo = box.lo.cwiseMin(v);
    box.hi = box.hi.cwiseMax(v);
  }
  const double top = box.hi.z();
  // The GSD distance (paper 000 eq. 1, CameraModel::MaxHeightForGsd).
  const double d = camera.MaxHeightForGsd(params.gsd_m);
  const double floor_z = ground_z + params.safety_altitude_m;
  const Eigen::Vector2d plan_lo = box.lo.head<2>(), plan_hi = box.hi.head<2>();
  Placer placer(caster, ground_z, params);
  // Set when the pattern's height had to go up to the safety altitude (the
  // GSD at the model then coarser than asked).
  bool raised_to_safety = false;
  auto at_least_safety = [&](double z) {
    if (z < floor_z) {
      raised_to_safety = true;
      return floor_z;
    }
    return z;
  };
  Pattern out;
  out.kind = kind;

  // The nadir grid over the plan box at d above the top (raised to the
  // safety altitude if need be), its spacing from the footprint on the top
  // and the overlaps: forward along the lines (the image's height, which
  // points along the heading at nadir), side across them (its width).
  auto nadir_grid = [&](Grid* g, double* z) -> absl::Status {
    *z = at_least_safety(top + d);
    const Eigen::Vector2d fp = camera.FootprintAt(*z - top);
    *g = MakeGrid(plan_lo, plan_hi, (1 - params.forward_overlap) * fp.y(),
                  (1 - params.side_overlap) * fp.x());
    return absl::OkStatus();
  };

  switch (kind) {
    case PatternKind::kNadirGrid: {
      Grid g;
      double z = 0;
      RETURN_IF_ERROR(nadir_grid(&g, &z));
      if (g.stations() > static_cast<int64_t>(params.max_images))
        return TooMany(g.stations(), params.max_images);
      FlyGrid(g, z, std::nullopt, &placer, &out);
      out.description = StrCat(
          "nadir grid ", g.n_across, " lines x ", g.n_along, " at ",
          Fixed(z - top, 1), " m above the top (z ", Fixed(z, 1), "), spacing ",
          Fixed(g.along, 1), " m along x ", Fixed(g.across, 1), " m across, ",
          std::lround(100 * params.forward_overlap), "/",
          std::lround(100 * params.side_overlap), " % overlap");
      break;
    }
    case PatternKind::kObliqueFiveDirection: {
      // The obliques' axis meets the top at slant distance d; the nadir of
      // the same station is nearer (finer GSD). Stations padded by the
      // obliques' horizontal reach to the top, so the outward-facing
      // facades at the border lie in the inward-looking obliques.
      const double sin_p = std::sin(-params.oblique_pitch_rad);
      const double z = at_least_safety(top + d * sin_p);
      const double h = z - top;
      const double pad = h / std::tan(-params.oblique_pitch_rad);
      const Eigen::Vector2d fp = camera.FootprintAt(h);
      const Grid g = MakeGrid(plan_lo - Eigen::Vector2d::Constant(pad),
                              plan_hi + Eigen::Vector2d::Constant(pad),
                              (1 - params.forward_overlap) * fp.y(),
                              (1 - params.side_overlap) * fp.x());
      if (5 * g.stations() > static_cast<int64_t>(params.max_images))
        return TooMany(5 * g.stations(), params.max_images);
      FlyGrid(g, z, params.oblique_pitch_rad, &placer, &out);
      out.description =
          StrCat("five-direction grid ", g.n_across, " lines x ", g.n_along,
                 " at ", Fixed(h, 1), " m above the top, obliques at ",
                 Fixed(params.oblique_pitch_rad * 180 / kPi, 0), " deg, ",
                 Fixed(pad, 1), " m padding, spacing ", Fixed(g.along, 1),
                 " x ", Fixed(g.across, 1), " m");
      break;
    }
    case PatternKind::kOrbitRings: {
      // Rings around the plan's convex hull at the horizontal distance
      // that puts the facade at slant distance d under the orbit pitch,
      // each camera facing the nearest hull point; ring cameras from the
      // safety altitude (or from where the axis meets the ground) up,
      // stepped by the side overlap of the image height on the facade,
      // until a ring aims at or above the top; stations along a ring by
      // the forward overlap of the image width.
      const double cos_o = std::cos(params.orbit_pitch_rad);
      const double sin_o = std::sin(-params.orbit_pitch_rad);
      const double r = d * cos_o, rise = d * sin_o;
      const Eigen::Vector2d fp = camera.FootprintAt(d);
      const double step_z = (1 - params.side_overlap) * fp.y();
      const double step_s = (1 - params.forward_overlap) * fp.x();
      const double z0 = std::max(floor_z, ground_z + rise);
      const double aim0 = z0 - rise;
      const int64_t rings =
          1 +
          std::max<int64_t>(
              0, static_cast<int64_t>(std::ceil((top - aim0) / step_z - 1e-9)));
      const OffsetRing ring(PlanHull(model), r);
      const int64_t per_ring = std::max<int64_t>(
          4, static_cast<int64_t>(std::ceil(ring.length() / step_s - 1e-9)));
      Grid g;
      double z_nadir = 0;
      RETURN_IF_ERROR(nadir_grid(&g, &z_nadir));
      const int64_t total = rings * per_ring + g.stations();
      if (total > static_cast<int64_t>(params.max_images))
        return TooMany(total, params.max_images);
      for (int64_t k = 0; k < rings; ++k) {
        const double z = z0 + static_cast<double>(k) * step_z;
        for (int64_t i = 0; i < per_ring; ++i) {
          // Alternate rings run the other way round (serpentine in z).
          const int64_t idx = k % 2 == 0 ? i : (per_ring - i) % per_ring;
          const RingPoint rp =
              ring.At(ring.length() * static_cast<double>(idx) /
                      static_cast<double>(per_ring));
          Eigen::Vector2d out_dir = rp.position - rp.facing;
          out_dir.normalize();
          const auto p = placer.Place({rp.position.x(), rp.position.y(), z},
                                      {out_dir.x(), out_dir.y(), 0.0});
          if (!p) {
            ++out.removed;
            continue;
          }
          out.views.push_back(
              {*p, WrapHeading(std::atan2(-out_dir.x(), -out_dir.y())),
               params.orbit_pitch_rad});
        }
      }
      FlyGrid(g, z_nadir, std::nullopt, &placer, &out);
      out.description =
          StrCat(rings, " rings x ", per_ring, " at ", Fixed(r, 1),
                 " m from the footprint's hull, pitch ",
                 Fixed(params.orbit_pitch_rad * 180 / kPi, 0), " deg, z ",
                 Fixed(z0, 1), " + k x ", Fixed(step_z, 1),
                 " m; roofs: nadir grid ", g.n_across, " x ", g.n_along, " at ",
                 Fixed(z_nadir - top, 1), " m above the top");
      break;
    }
  }
  if (raised_to_safety) out.description += ", raised to the safety altitude";
  if (placer.moved() > 0)
    out.description += StrCat(", ", placer.moved(), " stations moved");
  if (out.removed > 0)
    out.description += StrCat(", ", out.removed, " stations removed");
  return out;
}

}  // namespace vantage::viewpoints
