#include "core/report/preview.h"

#include <cairo.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <limits>
#include <memory>
#include <numbers>

#include "core/common/status_macros.h"
#include "core/common/strings.h"
#include "core/report/palette.h"

namespace vantage::report {

namespace {

constexpr int kMinSidePx = 32;
constexpr int kMaxSidePx = 8192;
// No projected CRS has coordinates near this; beyond it the input is
// corrupt (and doubles lose the millimetres a plot still needs).
constexpr double kMaxCoordinateM = 1e9;

using Vec2 = Eigen::Vector2d;

// ---- layout -----------------------------------------------------------

// Sizes in pixels, scaled with the image so that a 4096 px preview looks
// like a 1024 px one, only sharper.
struct Layout {
  double unit = 1;  // one "point": line widths, marker sizes
  double font = 12;
  double pad = 8;
  double title_height = 0;
  double legend_width = 0;
};

struct Extent {
  Vec2 min = Vec2::Constant(std::numeric_limits<double>::infinity());
  Vec2 max = Vec2::Constant(-std::numeric_limits<double>::infinity());
  bool empty() const { return !(min.array() <= max.array()).all(); }
  void Add(const Vec2& p) {
    min = min.cwiseMin(p);
    max = max.cwiseMax(p);
  }
};

absl::Status CheckPoint(const Vec2& p, std::string_view what) {
  if (!std::isfinite(p.x()) || !std::isfinite(p.y())) {
    return absl::InvalidArgumentError(
        StrCat("preview: a ", what, " has a non-finite coordinate"));
  }
  if (std::abs(p.x()) > kMaxCoordinateM || std::abs(p.y()) > kMaxCoordinateM) {
    return absl::InvalidArgumentError(
        StrCat("preview: a ", what, " coordinate (", p.x(), ", ", p.y(),
               ") is beyond 1e9 m: not a projected CRS in metres"));
  }
  return absl::OkStatus();
}

// Checks every coordinate and collects the extent the map is fitted to:
// the mission (routes, homes, viewpoints, ROIs), or the scenes without one.
absl::StatusOr<Extent> CheckAndMeasure(const PreviewInput& in) {
  Extent focus;
  Extent scene;
  for (const auto& r : in.routes) {
    if (r.uav_index < 0) {
      return absl::InvalidArgumentError("preview: a route's uav_index is < 0");
    }
    for (const auto& p : r.points) {
      RETURN_IF_ERROR(CheckPoint(p.position, "route point"));
      focus.Add(p.position);
    }
    if (r.home.has_value()) {
      RETURN_IF_ERROR(CheckPoint(*r.home, "home"));
      focus.Add(*r.home);
    }
  }
  for (const auto& v : in.viewpoints) {
    RETURN_IF_ERROR(CheckPoint(v.position, "viewpoint"));
    focus.Add(v.position);
  }
  for (const auto& roi : in.rois) {
    for (const auto& ring : roi.rings) {
      for (const auto& p : ring) {
        RETURN_IF_ERROR(CheckPoint(p, "ROI vertex"));
        focus.Add(p);
      }
    }
  }
  for (const auto& ring : in.footprint_fill) {
    for (const auto& p : ring) {
      RETURN_IF_ERROR(CheckPoint(p, "footprint vertex"));
      scene.Add(p);
    }
  }
  for (const auto& line : in.footprint_outline) {
    for (const auto& p : line) {
      RETURN_IF_ERROR(CheckPoint(p, "footprint vertex"));
      scene.Add(p);
    }
  }
  for (const auto& ring : in.extents) {
    for (const auto& p : ring) {
      RETURN_IF_ERROR(CheckPoint(p, "extent vertex"));
      scene.Add(p);
    }
  }
  return focus.empty() ? scene : focus;
}

// A font size for a text measured without a cairo context: the toy API's
// advance of an average sans glyph is about 0.55 em.
constexpr double kAverageGlyphEm = 0.55;

Layout MakeLayout(const PreviewInput& in, int width, int height) {
  Layout l;
  l.unit = std::max(0.5, std::min(width, height) / 800.0);
  l.font = 12 * l.unit;
  l.pad = 8 * l.unit;
  l.title_height =
      l.pad + 1.5 * l.font + (in.subtitle.empty() ? 0 : 1.3 * l.font) + l.pad;
  // The legend's widest line: "drone 12: 12,345 m, 999 waypoints, 1 h 59
  // min, 3 sorties" is about 52 glyphs; the panel takes at most 34 % of
  // the image.
  l.legend_width = std::min(0.34 * width, (52 * kAverageGlyphEm + 4) * l.font);
  return l;
}

// ---- numbers and text ---------------------------------------------------

// 1234.5 -> "1,235".
std::string Thousands(double v) {
  const long long n = std::llround(std::abs(v));
  std::string digits = std::to_string(n);
  std::string out;
  const int len = static_cast<int>(digits.size());
  for (int i = 0; i < len; ++i) {
    out += digits[static_cast<size_t>(i)];
    const int left = len - 1 - i;
    if (left > 0 && left % 3 == 0) out += ',';
  }
  return v < 0 && n != 0 ? "-" + out : out;
}

std::string Duration(double seconds) {
  const long long s = std::llround(std::max(0.0, seconds));
  if (s >= 3600) {
    return StrCat(s / 3600, " h ", (s % 3600) / 60 < 10 ? "0" : "",
                  (s % 3600) / 60, " min");
  }
  if (s >= 60) return StrCat(s / 60, " min ", s % 60, " s");
  return StrCat(s, " s");
}

std::string LegendLine(const PreviewRoute& r) {
  std::string line =
      StrCat("drone ", r.uav_index, ": ", Thousands(r.length_m), " m, ",
             r.survey_waypoints,
             r.survey_waypoints == 1 ? " waypoint, " : " waypoints, ",
             r.flight_time_s > 0 ? Duration(r.flight_time_s) : "time n/a");
  if (r.sortie_count > 1) line += StrCat(", ", r.sortie_count, " sorties");
  return line;
}

// ---- clipping (Cairo's device space is 24.8 fixed point: coordinates far
// outside the image must never reach it) -----------------------------------

struct Box {
  double x0, y0, x1, y1;
};

// Liang-Barsky: the part of segment a-b inside `box`, or false.
bool ClipSegment(const Box& box, Vec2* a, Vec2* b) {
  const Vec2 d = *b - *a;
  double t0 = 0, t1 = 1;
  const std::array<double, 4> p = {-d.x(), d.x(), -d.y(), d.y()};
  const std::array<double, 4> q = {a->x() - box.x0, box.x1 - a->x(),
                                   a->y() - box.y0, box.y1 - a->y()};
  for (int i = 0; i < 4; ++i) {
    if (p[i] == 0) {
      if (q[i] < 0) return false;
      continue;
    }
    const double t = q[i] / p[i];
    if (p[i] < 0) {
      t0 = std::max(t0, t);
    } else {
      t1 = std::min(t1, t);
    }
    if (t0 > t1) return false;
  }
  const Vec2 start = *a;
  *a = start + t0 * d;
  *b = start + t1 * d;
  return true;
}

// Sutherland-Hodgman against `box`; keeps the ring's orientation.
std::vector<Vec2> ClipRing(const Box& box, std::vector<Vec2> ring) {
  const auto clip = [&](auto inside, auto cut) {
    std::vector<Vec2> out;
    const size_t n = ring.size();
    for (size_t i = 0; i < n; ++i) {
      const Vec2& cur = ring[i];
      const Vec2& prev = ring[(i + n - 1) % n];
      const bool in_cur = inside(cur);
      const bool in_prev = inside(prev);
      if (in_cur != in_prev) out.push_back(cut(prev, cur));
      if (in_cur) out.push_back(cur);
    }
    ring = std::move(out);
  };
  const auto at_x = [](double x) {
    return [x](const Vec2& a, const Vec2& b) {
      const double t = (x - a.x()) / (b.x() - a.x());
      return Vec2(x, a.y() + t * (b.y() - a.y()));
    };
  };
  const auto at_y = [](double y) {
    return [y](const Vec2& a, const Vec2& b) {
      const double t = (y - a.y()) / (b.y() - a.y());
      return Vec2(a.x() + t * (b.x() - a.x()), y);
    };
  };
  clip([&](const Vec2& p) { return p.x() >= box.x0; }, at_x(box.x0));
  clip([&](const Vec2& p) { return p.x() <= box.x1; }, at_x(box.x1));
  clip([&](const Vec2& p) { return p.y() >= box.y0; }, at_y(box.y0));
  clip([&](const Vec2& p) { return p.y() <= box.y1; }, at_y(box.y1));
  return ring;
}

// ---- drawing --------------------------------------------------------------

struct CairoDeleter {
  void operator()(cairo_t* c) const { cairo_destroy(c); }
  void operator()(cairo_surface_t* s) const { cairo_surface_destroy(s); }
  void operator()(cairo_pattern_t* p) const { cairo_pattern_destroy(p); }
};

void SetRgb(cairo_t* cr, const Rgb& c, double alpha = 1.0) {
  cairo_set_source_rgba(cr, c.r / 255.0, c.g / 255.0, c.b / 255.0, alpha);
}

constexpr Rgb kInk = {0x21, 0x21, 0x21};
constexpr Rgb kGrey = {0x80, 0x80, 0x80};
constexpr Rgb kFootprintFill = {0xD4, 0xD4, 0xD4};
constexpr Rgb kFootprintLine = {0x8A, 0x8A, 0x8A};
constexpr Rgb kMapBackground = {0xFA, 0xFA, 0xF8};
constexpr Rgb kRoiInk = {0x3A, 0x3A, 0x3A};

class Painter {
 public:
  Painter(cairo_t* cr, const PreviewFrame& f, const Layout& l)
      : cr_(cr), f_(f), l_(l) {
    // Geometry may reach 64 px beyond the map (strokes, markers); the
    // cairo clip hides it.
    guard_ = {f.map_left - 64, f.map_top - 64, f.map_left + f.map_width + 64,
              f.map_top + f.map_height + 64};
  }

  Vec2 Px(const Vec2& w) const { return f_.ToPixel(w); }
  bool Visible(const Vec2& px) const {
    return px.x() >= guard_.x0 && px.x() <= guard_.x1 && px.y() >= guard_.y0 &&
           px.y() <= guard_.y1;
  }

  // Adds a closed ring (world coordinates) to the current path, clipped.
  void AddRing(const geometry::Ring2& ring, bool force_ccw) {
    if (ring.size() < 3) return;
    std::vector<Vec2> px;
    px.reserve(ring.size());
    for (const auto& p : ring) px.push_back(Px(p));
    // World counter-clockwise is device clockwise (y flips): every ring of
    // a non-zero fill must turn the same way to fill as a union.
    if (force_ccw && geometry::SignedArea(ring) < 0) {
      std::reverse(px.begin(), px.end());
    }
    px = ClipRing(guard_, std::move(px));
    if (px.size() < 3) return;
    cairo_move_to(cr_, px[0].x(), px[0].y());
    for (size_t i = 1; i < px.size(); ++i)
      cairo_line_to(cr_, px[i].x(), px[i].y());
    cairo_close_path(cr_);
  }

  // Adds an open polyline (world coordinates), clipped segment by segment.
  void AddPolyline(const std::vector<Vec2>& pts) {
    bool have_end = false;
    Vec2 end;
    for (size_t i = 1; i < pts.size(); ++i) {
      Vec2 a = Px(pts[i - 1]);
      Vec2 b = Px(pts[i]);
      if (!ClipSegment(guard_, &a, &b)) {
        have_end = false;
        continue;
      }
      if (!have_end || a != end) cairo_move_to(cr_, a.x(), a.y());
      cairo_line_to(cr_, b.x(), b.y());
      end = b;
      have_end = true;
    }
  }

  void Text(const std::string& s, double x, double y, double size,
            bool bold = false) {
    cairo_select_font_face(
        cr_, "sans-serif", CAIRO_FONT_SLANT_NORMAL,
        bold ? CAIRO_FONT_WEIGHT_BOLD : CAIRO_FONT_WEIGHT_NORMAL);
    cairo_set_font_size(cr_, size);
    cairo_move_to(cr_, x, y);
    cairo_show_text(cr_, s.c_str());
  }
  double TextWidth(const std::string& s, double size, bool bold = false) {
    cairo_select_font_face(
        cr_, "sans-serif", CAIRO_FONT_SLANT_NORMAL,
        bold ? CAIRO_FONT_WEIGHT_BOLD : CAIRO_FONT_WEIGHT_NORMAL);
    cairo_set_font_size(cr_, size);
    cairo_text_extents_t e;
    cairo_text_extents(cr_, s.c_str(), &e);
    return e.x_advance;
  }
  // Text with a white halo, readable over routes and footprints.
  void HaloText(const std::string& s, double x, double y, double size,
                const Rgb& colour) {
    cairo_select_font_face(cr_, "sans-serif", CAIRO_FONT_SLANT_NORMAL,
                           CAIRO_FONT_WEIGHT_BOLD);
    cairo_set_font_size(cr_, size);
    cairo_move_to(cr_, x, y);
    cairo_text_path(cr_, s.c_str());
    cairo_set_source_rgb(cr_, 1, 1, 1);
    cairo_set_line_width(cr_, 3 * l_.unit);
    cairo_set_line_join(cr_, CAIRO_LINE_JOIN_ROUND);
    cairo_stroke_preserve(cr_);
    SetRgb(cr_, colour);
    cairo_fill(cr_);
  }

  void RouteDash(int uav_index) {
    const int cycle = PaletteCycle(uav_index) % 4;
    const double u = l_.unit;
    const std::array<std::array<double, 2>, 4> dashes = {
        {{0, 0}, {10 * u, 5 * u}, {2 * u, 4 * u}, {14 * u, 4 * u}}};
    if (cycle == 0) {
      cairo_set_dash(cr_, nullptr, 0, 0);
    } else {
      cairo_set_dash(cr_, dashes[static_cast<size_t>(cycle)].data(), 2, 0);
    }
  }

  // An up-pointing triangle centred at `c` (pixels): the home marker.
  void Triangle(const Vec2& c, double side) {
    const double h = side * std::sqrt(3.0) / 2;
    cairo_move_to(cr_, c.x(), c.y() - 2 * h / 3);
    cairo_line_to(cr_, c.x() + side / 2, c.y() + h / 3);
    cairo_line_to(cr_, c.x() - side / 2, c.y() + h / 3);
    cairo_close_path(cr_);
  }

  // A chevron at the middle of a leg, pointing along it.
  void Chevron(const Vec2& a, const Vec2& b, double size) {
    const Vec2 d = b - a;
    const double len = d.norm();
    if (len < 6 * size) return;
    const Vec2 u = d / len;
    const Vec2 n(-u.y(), u.x());
    const Vec2 tip = a + 0.5 * d + u * size * 0.5;
    const Vec2 l = tip - u * size + n * size * 0.6;
    const Vec2 r = tip - u * size - n * size * 0.6;
    if (!Visible(tip)) return;
    cairo_move_to(cr_, l.x(), l.y());
    cairo_line_to(cr_, tip.x(), tip.y());
    cairo_line_to(cr_, r.x(), r.y());
  }

  cairo_t* cr() const { return cr_; }

 private:
  cairo_t* cr_;
  const PreviewFrame& f_;
  const Layout& l_;
  Box guard_;
};

// A 45-degree hatch, the ROI fill: readable in greyscale prints and for
// every colour vision, and the routes stay visible through it.
std::unique_ptr<cairo_pattern_t, CairoDeleter> HatchPattern(double unit) {
  const int n = std::max(4, static_cast<int>(std::lround(8 * unit)));
  std::unique_ptr<cairo_surface_t, CairoDeleter> tile(
      cairo_image_surface_create(CAIRO_FORMAT_ARGB32, n, n));
  std::unique_ptr<cairo_t, CairoDeleter> c(cairo_create(tile.get()));
  SetRgb(c.get(), kRoiInk, 0.75);
  cairo_set_line_width(c.get(), std::max(1.0, unit));
  // The diagonal plus its two neighbours so that tiles join seamlessly.
  for (int k = -1; k <= 1; ++k) {
    cairo_move_to(c.get(), k * n, n);
    cairo_line_to(c.get(), k * n + n, 0);
  }
  cairo_stroke(c.get());
  std::unique_ptr<cairo_pattern_t, CairoDeleter> p(
      cairo_pattern_create_for_surface(tile.get()));
  cairo_pattern_set_extend(p.get(), CAIRO_EXTEND_REPEAT);
  return p;
}

void DrawMap(Painter& p, const PreviewInput& in, const PreviewFrame& f,
             const Layout& l, int max_labels) {
  cairo_t* cr = p.cr();
  const double u = l.unit;
  cairo_save(cr);
  cairo_rectangle(cr, f.map_left, f.map_top, f.map_width, f.map_height);
  cairo_clip(cr);
  SetRgb(cr, kMapBackground);
  cairo_paint(cr);
  cairo_set_line_cap(cr, CAIRO_LINE_CAP_ROUND);
  cairo_set_line_join(cr, CAIRO_LINE_JOIN_ROUND);

  // Scene extents (point clouds): dashed grey rectangles.
  if (!in.extents.empty()) {
    for (const auto& ring : in.extents) p.AddRing(ring, false);
    SetRgb(cr, kGrey);
    cairo_set_line_width(cr, 1.2 * u);
    const std::array<double, 2> dash = {6 * u, 4 * u};
    cairo_set_dash(cr, dash.data(), 2, 0);
    cairo_stroke(cr);
    cairo_set_dash(cr, nullptr, 0, 0);
  }
  // Footprints: one non-zero fill (the union), then the outlines.
  if (!in.footprint_fill.empty()) {
    cairo_set_fill_rule(cr, CAIRO_FILL_RULE_WINDING);
    for (const auto& ring : in.footprint_fill) p.AddRing(ring, true);
    SetRgb(cr, kFootprintFill);
    cairo_fill(cr);
  }
  if (!in.footprint_outline.empty()) {
    for (const auto& line : in.footprint_outline) p.AddPolyline(line);
    SetRgb(cr, kFootprintLine);
    cairo_set_line_width(cr, 1.0 * u);
    cairo_stroke(cr);
  }
  // ROIs: hatched, with an outline; holes by the even-odd rule.
  if (!in.rois.empty()) {
    const auto hatch = HatchPattern(u);
    cairo_set_fill_rule(cr, CAIRO_FILL_RULE_EVEN_ODD);
    for (const auto& roi : in.rois) {
      for (const auto& ring : roi.rings) p.AddRing(ring, false);
    }
    cairo_set_source(cr, hatch.get());
    cairo_fill_preserve(cr);
    SetRgb(cr, kRoiInk);
    cairo_set_line_width(cr, 1.4 * u);
    cairo_stroke(cr);
    cairo_set_fill_rule(cr, CAIRO_FILL_RULE_WINDING);
  }

  std::vector<const PreviewRoute*> routes;
  for (const auto& r : in.routes) routes.push_back(&r);
  std::stable_sort(routes.begin(), routes.end(),
                   [](const PreviewRoute* a, const PreviewRoute* b) {
                     return a->uav_index < b->uav_index;
                   });
  // Routes: a white casing under each line keeps crossing routes apart.
  for (const PreviewRoute* r : routes) {
    std::vector<Vec2> pts;
    for (const auto& q : r->points) pts.push_back(q.position);
    p.AddPolyline(pts);
    cairo_set_source_rgb(cr, 1, 1, 1);
    cairo_set_line_width(cr, 5 * u);
    cairo_stroke_preserve(cr);
    SetRgb(cr, DroneColour(r->uav_index));
    cairo_set_line_width(cr, 2.5 * u);
    p.RouteDash(r->uav_index);
    cairo_stroke(cr);
    cairo_set_dash(cr, nullptr, 0, 0);
    // Direction of flight on every long enough leg.
    for (size_t i = 1; i < pts.size(); ++i)
      p.Chevron(p.Px(pts[i - 1]), p.Px(pts[i]), 5 * u);
    SetRgb(cr, DroneColour(r->uav_index));
    cairo_set_line_width(cr, 2 * u);
    cairo_stroke(cr);
  }
  // Viewpoints: white circles ringed in their drone's colour.
  for (const auto& v : in.viewpoints) {
    const Vec2 c = p.Px(v.position);
    if (!p.Visible(c)) continue;
    cairo_new_sub_path(cr);
    cairo_arc(cr, c.x(), c.y(), 3.5 * u, 0, 2 * std::numbers::pi);
    cairo_set_source_rgb(cr, 1, 1, 1);
    cairo_fill_preserve(cr);
    SetRgb(cr, v.uav_index >= 0 ? DroneColour(v.uav_index) : kGrey);
    cairo_set_line_width(cr, 1.6 * u);
    cairo_stroke(cr);
  }
  // Waypoint order: survey points numbered from 1 per drone, every k-th
  // when there are many (the first and the last always).
  // Labels that would overlap one already drawn are skipped (dense
  // clusters of viewpoints); the first and last of a drone always show.
  std::vector<Box> drawn;
  const double label_h = 0.8 * l.font;
  for (const PreviewRoute* r : routes) {
    int n = 0;
    for (const auto& q : r->points) n += q.kind == RoutePointKind::kSurvey;
    const int step = std::max(1, (n + max_labels - 1) / max_labels);
    int k = 0;
    for (const auto& q : r->points) {
      if (q.kind != RoutePointKind::kSurvey) continue;
      ++k;
      if (k != 1 && k != n && (k - 1) % step != 0) continue;
      const Vec2 c = p.Px(q.position);
      if (!p.Visible(c)) continue;
      const std::string text = std::to_string(k);
      const Box box = {c.x() + 5 * u, c.y() - 5 * u - label_h,
                       c.x() + 5 * u + 0.62 * label_h * text.size(),
                       c.y() - 5 * u};
      const bool overlaps =
          std::any_of(drawn.begin(), drawn.end(), [&](const Box& b) {
            return box.x0 < b.x1 && b.x0 < box.x1 && box.y0 < b.y1 &&
                   b.y0 < box.y1;
          });
      if (overlaps && k != 1 && k != n) continue;
      drawn.push_back(box);
      p.HaloText(text, box.x0, box.y1, label_h, kInk);
    }
  }
  // Homes on top: triangles in the drone's colour.
  for (const PreviewRoute* r : routes) {
    if (!r->home.has_value()) continue;
    const Vec2 c = p.Px(*r->home);
    if (!p.Visible(c)) continue;
    p.Triangle(c, 13 * u);
    SetRgb(cr, DroneColour(r->uav_index));
    cairo_fill_preserve(cr);
    SetRgb(cr, kInk);
    cairo_set_line_width(cr, 1.4 * u);
    cairo_stroke(cr);
  }
  cairo_restore(cr);
  // The map's frame.
  SetRgb(cr, kGrey);
  cairo_set_line_width(cr, 1);
  cairo_rectangle(cr, f.map_left + 0.5, f.map_top + 0.5, f.map_width - 1,
                  f.map_height - 1);
  cairo_stroke(cr);
}

void DrawScaleBar(Painter& p, const PreviewFrame& f, const Layout& l) {
  cairo_t* cr = p.cr();
  const double u = l.unit;
  const double len = std::round(f.scale_bar_m * f.scale);
  const double x = f.scale_bar_left_px;
  const double y = f.scale_bar_y_px;
  const double h = std::max(2.0, std::round(5 * u));
  const std::string label = ScaleBarLabel(f.scale_bar_m);
  // A white box behind the bar and its label.
  cairo_set_source_rgba(cr, 1, 1, 1, 0.85);
  cairo_rectangle(cr, x - l.pad / 2, y - 1.6 * l.font - l.pad / 2, len + l.pad,
                  1.6 * l.font + h + l.pad);
  cairo_fill(cr);
  // The bar itself: pixel-aligned solid ink so that its length is exact.
  SetRgb(cr, {0, 0, 0});
  cairo_rectangle(cr, x, y, len, h);
  cairo_fill(cr);
  SetRgb(cr, kInk);
  p.Text(label, x, y - 0.4 * l.font, l.font);
}

void DrawNorthArrow(Painter& p, const PreviewFrame& f, const Layout& l,
                    const std::string& crs) {
  cairo_t* cr = p.cr();
  const double u = l.unit;
  const double cx = f.map_left + l.pad + 3 * l.font;
  const double top = f.map_top + l.pad + 1.4 * l.font;
  const double len = 3.2 * l.font;
  const std::string note = "grid north";
  const std::string crs_note = crs.empty() ? "" : crs;
  const double box_w =
      std::max({p.TextWidth(note, 0.8 * l.font),
                p.TextWidth(crs_note, 0.8 * l.font), 2.0 * l.font}) +
      l.pad;
  cairo_set_source_rgba(cr, 1, 1, 1, 0.85);
  cairo_rectangle(cr, cx - box_w / 2, f.map_top + l.pad / 2, box_w,
                  len + 4.2 * l.font);
  cairo_fill(cr);
  // Half-filled arrow head: the classic map north arrow.
  SetRgb(cr, kInk);
  cairo_move_to(cr, cx, top);
  cairo_line_to(cr, cx + 0.5 * l.font, top + len);
  cairo_line_to(cr, cx, top + 0.75 * len);
  cairo_close_path(cr);
  cairo_fill(cr);
  cairo_move_to(cr, cx, top);
  cairo_line_to(cr, cx - 0.5 * l.font, top + len);
  cairo_line_to(cr, cx, top + 0.75 * len);
  cairo_close_path(cr);
  cairo_set_line_width(cr, 1.2 * u);
  cairo_stroke(cr);
  p.Text("N", cx - p.TextWidth("N", 1.1 * l.font, true) / 2, top - 0.2 * l.font,
         1.1 * l.font, true);
  p.Text(note, cx - p.TextWidth(note, 0.8 * l.font) / 2,
         top + len + 1.1 * l.font, 0.8 * l.font);
  p.Text(crs_note, cx - p.TextWidth(crs_note, 0.8 * l.font) / 2,
         top + len + 2.1 * l.font, 0.8 * l.font);
}

void DrawLegend(Painter& p, const PreviewInput& in, const Layout& l, int width,
                int height) {
  cairo_t* cr = p.cr();
  const double u = l.unit;
  const double left = width - l.legend_width + l.pad;
  const double row = 1.6 * l.font;
  double y = l.title_height + l.pad + l.font;
  const double bottom = height - l.pad;
  SetRgb(cr, kInk);
  p.Text("Legend", left, y, 1.1 * l.font, true);
  y += row;
  const double swatch = 2.2 * l.font;
  const double text_x = left + swatch + 0.6 * l.font;
  std::vector<const PreviewRoute*> routes;
  for (const auto& r : in.routes) routes.push_back(&r);
  std::stable_sort(routes.begin(), routes.end(),
                   [](const PreviewRoute* a, const PreviewRoute* b) {
                     return a->uav_index < b->uav_index;
                   });
  // Room for the drones: what is left below after the symbol rows.
  const int symbol_rows = 6;
  const int fit =
      std::max(1, static_cast<int>((bottom - y) / row) - symbol_rows - 1);
  const int shown = std::min(fit, static_cast<int>(routes.size()));
  for (int i = 0; i < shown; ++i) {
    const PreviewRoute& r = *routes[static_cast<size_t>(i)];
    const double mid = y - 0.35 * l.font;
    cairo_move_to(cr, left, mid);
    cairo_line_to(cr, left + swatch, mid);
    SetRgb(cr, DroneColour(r.uav_index));
    cairo_set_line_width(cr, 3 * u);
    p.RouteDash(r.uav_index);
    cairo_stroke(cr);
    cairo_set_dash(cr, nullptr, 0, 0);
    SetRgb(cr, kInk);
    p.Text(LegendLine(r), text_x, y, 0.9 * l.font);
    y += row;
  }
  if (shown < static_cast<int>(routes.size())) {
    SetRgb(cr, kInk);
    p.Text(StrCat("... and ", routes.size() - static_cast<size_t>(shown),
                  " more drones"),
           text_x, y, 0.9 * l.font);
    y += row;
  }
  y += 0.4 * row;
  const auto symbol_row = [&](const std::string& text, auto draw) {
    if (y > bottom) return;
    draw(Vec2(left + swatch / 2, y - 0.35 * l.font));
    SetRgb(cr, kInk);
    p.Text(text, text_x, y, 0.9 * l.font);
    y += row;
  };
  if (!routes.empty()) {
    symbol_row("take-off / home", [&](const Vec2& c) {
      p.Triangle(c, 13 * u);
      SetRgb(cr, kFootprintFill);
      cairo_fill_preserve(cr);
      SetRgb(cr, kInk);
      cairo_set_line_width(cr, 1.4 * u);
      cairo_stroke(cr);
    });
    symbol_row("viewpoint (photo), n = flying order", [&](const Vec2& c) {
      cairo_new_sub_path(cr);
      cairo_arc(cr, c.x(), c.y(), 3.5 * u, 0, 2 * std::numbers::pi);
      cairo_set_source_rgb(cr, 1, 1, 1);
      cairo_fill_preserve(cr);
      SetRgb(cr, kInk);
      cairo_set_line_width(cr, 1.6 * u);
      cairo_stroke(cr);
    });
  } else if (!in.viewpoints.empty()) {
    symbol_row("viewpoint", [&](const Vec2& c) {
      cairo_new_sub_path(cr);
      cairo_arc(cr, c.x(), c.y(), 3.5 * u, 0, 2 * std::numbers::pi);
      SetRgb(cr, kGrey);
      cairo_set_line_width(cr, 1.6 * u);
      cairo_stroke(cr);
    });
  }
  const double box = 0.9 * l.font;
  if (!in.rois.empty()) {
    const auto hatch = HatchPattern(u);
    symbol_row("region of interest", [&](const Vec2& c) {
      cairo_rectangle(cr, c.x() - box, c.y() - box / 2, 2 * box, box);
      cairo_set_source(cr, hatch.get());
      cairo_fill_preserve(cr);
      SetRgb(cr, kRoiInk);
      cairo_set_line_width(cr, 1.4 * u);
      cairo_stroke(cr);
    });
  }
  if (!in.footprint_fill.empty() || !in.footprint_outline.empty()) {
    symbol_row("building / scene footprint", [&](const Vec2& c) {
      cairo_rectangle(cr, c.x() - box, c.y() - box / 2, 2 * box, box);
      SetRgb(cr, kFootprintFill);
      cairo_fill_preserve(cr);
      SetRgb(cr, kFootprintLine);
      cairo_set_line_width(cr, 1.0 * u);
      cairo_stroke(cr);
    });
  }
  if (!in.extents.empty()) {
    symbol_row("point cloud extent", [&](const Vec2& c) {
      cairo_rectangle(cr, c.x() - box, c.y() - box / 2, 2 * box, box);
      SetRgb(cr, kGrey);
      cairo_set_line_width(cr, 1.2 * u);
      const std::array<double, 2> dash = {4 * u, 3 * u};
      cairo_set_dash(cr, dash.data(), 2, 0);
      cairo_stroke(cr);
      cairo_set_dash(cr, nullptr, 0, 0);
    });
  }
}

void DrawTitle(Painter& p, const PreviewInput& in, const Layout& l) {
  SetRgb(p.cr(), kInk);
  std::string line = in.title;
  if (!in.crs.empty())
    line += StrCat(line.empty() ? "" : "   ", "CRS ", in.crs);
  p.Text(line, l.pad, l.pad + 1.2 * l.font, 1.4 * l.font, true);
  if (!in.subtitle.empty()) {
    p.Text(in.subtitle, l.pad, l.pad + 1.5 * l.font + 1.1 * l.font,
           0.9 * l.font);
  }
}

cairo_status_t AppendPng(void* closure, const unsigned char* data,
                         unsigned int length) {
  static_cast<std::string*>(closure)->append(
      reinterpret_cast<const char*>(data), length);
  return CAIRO_STATUS_SUCCESS;
}

}  // namespace

double NiceScaleLength(double max_m) {
  if (!(max_m > 0) || !std::isfinite(max_m)) return 0;
  double p = std::pow(10.0, std::floor(std::log10(max_m)));
  // log10 rounding: make sure p <= max_m < 10 p.
  while (p > max_m) p /= 10;
  while (p * 10 <= max_m) p *= 10;
  for (const double m : {5.0, 2.0, 1.0}) {
    if (m * p <= max_m) return m * p;
  }
  return p;
}

std::string ScaleBarLabel(double metres) {
  if (metres >= 1000) {
    const double km = metres / 1000;
    if (km == std::floor(km)) return StrCat(Thousands(km), " km");
    return StrCat(km, " km");
  }
  if (metres >= 1) return StrCat(static_cast<long long>(metres), " m");
  if (metres >= 0.01) return StrCat(std::lround(metres * 100), " cm");
  return StrCat(metres, " m");
}

absl::StatusOr<PreviewFrame> ComputePreviewFrame(
    const PreviewInput& input, const PreviewOptions& options) {
  const int w = options.width_px;
  const int h = options.height_px;
  if (w < kMinSidePx || w > kMaxSidePx || h < kMinSidePx || h > kMaxSidePx) {
    return absl::InvalidArgumentError(StrCat("preview size ", w, " x ", h,
                                             " px: each side must be in ",
                                             kMinSidePx, "..", kMaxSidePx));
  }
  if (!(options.margin_fraction >= 0 && options.margin_fraction <= 1) ||
      !(options.min_extent_m > 0 && options.min_extent_m < 1e7)) {
    return absl::InvalidArgumentError(
        "preview: margin_fraction must be in [0, 1] and min_extent_m in (0, "
        "1e7)");
  }
  ASSIGN_OR_RETURN(Extent e, CheckAndMeasure(input));
  const Layout l = MakeLayout(input, w, h);
  PreviewFrame f;
  f.map_left = l.pad;
  f.map_top = l.title_height;
  f.map_width = std::max(1.0, w - l.legend_width - 2 * l.pad);
  f.map_height = std::max(1.0, h - l.title_height - l.pad);
  Vec2 centre = Vec2::Zero();
  Vec2 size = Vec2::Zero();
  if (!e.empty()) {
    centre = (e.min + e.max) / 2;
    size = e.max - e.min;
  }
  size *= 1 + 2 * options.margin_fraction;
  size = size.cwiseMax(Vec2::Constant(options.min_extent_m));
  f.x0 = centre.x();
  f.y0 = centre.y();
  f.scale = std::min(f.map_width / size.x(), f.map_height / size.y());
  f.offset_x = f.map_left + f.map_width / 2;
  f.offset_y = f.map_top + f.map_height / 2;
  // The bar may take a quarter of the map's width.
  f.scale_bar_m = NiceScaleLength(0.25 * f.map_width / f.scale);
  f.scale_bar_left_px = std::round(f.map_left + 2 * l.pad);
  f.scale_bar_y_px =
      std::round(f.map_top + f.map_height - 2 * l.pad - 5 * l.unit);
  return f;
}

absl::StatusOr<std::string> RenderPreview(const PreviewInput& input,
                                          const PreviewOptions& options) {
  ASSIGN_OR_RETURN(const PreviewFrame f, ComputePreviewFrame(input, options));
  const Layout l = MakeLayout(input, options.width_px, options.height_px);
  std::unique_ptr<cairo_surface_t, CairoDeleter> surface(
      cairo_image_surface_create(CAIRO_FORMAT_ARGB32, options.width_px,
                                 options.height_px));
  if (cairo_surface_status(surface.get()) != CAIRO_STATUS_SUCCESS) {
    return absl::InternalError(
        StrCat("preview: cairo surface: ",
               cairo_status_to_string(cairo_surface_status(surface.get()))));
  }
  std::unique_ptr<cairo_t, CairoDeleter> cr(cairo_create(surface.get()));
  cairo_set_source_rgb(cr.get(), 1, 1, 1);
  cairo_paint(cr.get());
  Painter p(cr.get(), f, l);
  DrawMap(p, input, f, l, std::max(2, options.max_order_labels_per_route));
  DrawScaleBar(p, f, l);
  DrawNorthArrow(p, f, l, input.crs);
  DrawLegend(p, input, l, options.width_px, options.height_px);
  DrawTitle(p, input, l);
  if (cairo_status(cr.get()) != CAIRO_STATUS_SUCCESS) {
    return absl::InternalError(StrCat(
        "preview: cairo: ", cairo_status_to_string(cairo_status(cr.get()))));
  }
  cairo_surface_flush(surface.get());
  std::string png;
  const cairo_status_t st =
      cairo_surface_write_to_png_stream(surface.get(), AppendPng, &png);
  if (st != CAIRO_STATUS_SUCCESS) {
    return absl::InternalError(
        StrCat("preview: PNG encoding: ", cairo_status_to_string(st)));
  }
  return png;
}

}  // namespace vantage::report
