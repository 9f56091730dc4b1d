#include "core/report/preview.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <fstream>
#include <memory>
#include <nlohmann/json.hpp>
#include <string>

#include "core/common/strings.h"
#include "core/report/palette.h"
#include "tests/support/png_image.h"
#include "tests/support/status_matchers.h"

namespace vantage::report {
namespace {

using ::testing::_;
using ::vantage::testing::StatusIs;
using Vec2 = Eigen::Vector2d;

// Cairo's own PNG reader: the test checks what a viewer would see, not
// the renderer's surface.
class Decoded {
 public:
  explicit Decoded(const std::string& png) : img_(png) {}
  bool ok() const { return img_.ok(); }
  int width() const { return img_.width(); }
  int height() const { return img_.height(); }
  Rgb At(int x, int y) const {
    const auto p = img_.At(x, y);
    return {p.r, p.g, p.b};
  }

 private:
  ::vantage::testing::PngImage img_;
};

bool Near(const Rgb& a, const Rgb& b, int tol = 24) {
  return std::abs(a.r - b.r) <= tol && std::abs(a.g - b.g) <= tol &&
         std::abs(a.b - b.b) <= tol;
}

PreviewRoute Route(int uav, std::vector<Vec2> pts) {
  PreviewRoute r;
  r.uav_index = uav;
  r.home = pts.front();
  for (size_t i = 0; i < pts.size(); ++i) {
    r.points.push_back(
        {pts[i], i == 0 ? RoutePointKind::kTakeoff : RoutePointKind::kSurvey});
  }
  r.length_m = 123;
  r.flight_time_s = 100;
  r.survey_waypoints = static_cast<int>(pts.size()) - 1;
  return r;
}

// Distance of pixel p from segment a-b.
double SegmentDistance(const Vec2& p, const Vec2& a, const Vec2& b) {
  const Vec2 d = b - a;
  const double t = std::clamp((p - a).dot(d) / d.squaredNorm(), 0.0, 1.0);
  return (a + t * d - p).norm();
}

// Two drones on two disjoint L-shaped routes, inside a projected CRS with
// realistic (RD New) coordinates.
PreviewInput TwoDrones() {
  PreviewInput in;
  in.title = "job-test · route";
  in.crs = "EPSG:28992";
  const Vec2 o(84900, 447500);
  in.routes.push_back(Route(0, {o, o + Vec2(100, 0), o + Vec2(100, 80)}));
  in.routes.push_back(
      Route(1, {o + Vec2(0, 20), o + Vec2(0, 100), o + Vec2(60, 100)}));
  return in;
}

TEST(RenderPreview, HasTheRequestedSizeAndIsAPng) {
  PreviewOptions o;
  o.width_px = 640;
  o.height_px = 480;
  auto png = RenderPreview(TwoDrones(), o);
  ASSERT_TRUE(png.ok()) << png.status();
  ASSERT_GE(png->size(), 8u);
  EXPECT_EQ(png->substr(1, 3), "PNG");
  Decoded img(*png);
  ASSERT_TRUE(img.ok());
  EXPECT_EQ(img.width(), 640);
  EXPECT_EQ(img.height(), 480);
}

TEST(RenderPreview, EachDronesColourLiesOnItsOwnRoute) {
  const PreviewInput in = TwoDrones();
  PreviewOptions o;
  o.width_px = 800;
  o.height_px = 600;
  auto frame = ComputePreviewFrame(in, o);
  ASSERT_TRUE(frame.ok()) << frame.status();
  auto png = RenderPreview(in, o);
  ASSERT_TRUE(png.ok()) << png.status();
  Decoded img(*png);
  ASSERT_TRUE(img.ok());
  for (int uav = 0; uav < 2; ++uav) {
    const Rgb colour = DroneColour(uav);
    std::vector<std::pair<Vec2, Vec2>> own, other;
    for (const auto& r : in.routes) {
      for (size_t i = 1; i < r.points.size(); ++i) {
        (r.uav_index == uav ? own : other)
            .push_back({frame->ToPixel(r.points[i - 1].position),
                        frame->ToPixel(r.points[i].position)});
      }
    }
    int hits = 0, stray = 0;
    for (int y = static_cast<int>(frame->map_top);
         y < static_cast<int>(frame->map_top + frame->map_height); ++y) {
      for (int x = static_cast<int>(frame->map_left);
           x < static_cast<int>(frame->map_left + frame->map_width); ++x) {
        if (!Near(img.At(x, y), colour, 8)) continue;
        ++hits;
        double d = 1e9;
        for (const auto& [a, b] : own)
          d = std::min(d, SegmentDistance(Vec2(x + 0.5, y + 0.5), a, b));
        // On the line (2.5 px wide at this size) or a home marker / chevron
        // of the drone, which sit on its route too.
        if (d > 9) ++stray;
      }
    }
    EXPECT_GT(hits, 200) << "drone " << uav << " is not drawn";
    EXPECT_EQ(stray, 0) << "drone " << uav << "'s colour off its route";
    // And the middle of every own leg is that colour.
    for (const auto& [a, b] : own) {
      const Vec2 mid = (a + b) / 2 + (b - a).normalized() * 20;
      EXPECT_TRUE(
          Near(img.At(static_cast<int>(mid.x()), static_cast<int>(mid.y())),
               colour, 40))
          << "drone " << uav << " leg middle at " << mid.transpose();
    }
  }
}

// The black bar's pixel run on its row equals scale_bar_m * pixels per
// metre, and that length is a round 1/2/5 x 10^k.
TEST(RenderPreview, ScaleBarLengthMatchesTheScale) {
  const PreviewInput in = TwoDrones();
  for (const auto& [w, h] :
       {std::pair{800, 600}, std::pair{1600, 1200}, std::pair{333, 901}}) {
    PreviewOptions o;
    o.width_px = w;
    o.height_px = h;
    auto frame = ComputePreviewFrame(in, o);
    ASSERT_TRUE(frame.ok());
    const double m = frame->scale_bar_m;
    const double mantissa = m / std::pow(10, std::floor(std::log10(m)));
    EXPECT_TRUE(std::abs(mantissa - 1) < 1e-9 ||
                std::abs(mantissa - 2) < 1e-9 || std::abs(mantissa - 5) < 1e-9)
        << m;
    auto png = RenderPreview(in, o);
    ASSERT_TRUE(png.ok());
    Decoded img(*png);
    const int y = static_cast<int>(frame->scale_bar_y_px) + 1;
    int x = static_cast<int>(frame->scale_bar_left_px);
    ASSERT_TRUE(Near(img.At(x, y), {0, 0, 0}, 4));
    int run = 0;
    while (x + run < img.width() && Near(img.At(x + run, y), {0, 0, 0}, 4))
      ++run;
    EXPECT_NEAR(run, m * frame->scale, 1.0) << w << "x" << h;
    // The bar is at most a quarter of the map and more than a tenth.
    EXPECT_LE(run, frame->map_width / 4 + 1);
    EXPECT_GE(run, frame->map_width / 25);
  }
}

TEST(RenderPreview, IsDeterministic) {
  auto a = RenderPreview(TwoDrones(), {.width_px = 300, .height_px = 200});
  auto b = RenderPreview(TwoDrones(), {.width_px = 300, .height_px = 200});
  ASSERT_TRUE(a.ok() && b.ok());
  EXPECT_EQ(*a, *b);
}

TEST(RenderPreview, NothingOrOnePointStillRenders) {
  PreviewInput empty;
  auto png = RenderPreview(empty, {.width_px = 200, .height_px = 150});
  ASSERT_TRUE(png.ok()) << png.status();
  EXPECT_EQ(Decoded(*png).width(), 200);

  PreviewInput one;
  one.routes.push_back(Route(0, {Vec2(5, 5)}));
  auto frame = ComputePreviewFrame(one, {});
  ASSERT_TRUE(frame.ok());
  // A zero extent is shown as min_extent_m around the point.
  EXPECT_NEAR(std::min(frame->map_width, frame->map_height) / frame->scale,
              PreviewOptions{}.min_extent_m, 1e-9);
  EXPECT_GT(frame->scale_bar_m, 0);
  EXPECT_TRUE(RenderPreview(one).ok());

  // All points on one line (zero width): still isotropic, no division by 0.
  PreviewInput line;
  line.routes.push_back(Route(0, {Vec2(0, 0), Vec2(500, 0)}));
  auto lf = ComputePreviewFrame(line, {});
  ASSERT_TRUE(lf.ok());
  EXPECT_TRUE(std::isfinite(lf->scale));
  EXPECT_TRUE(RenderPreview(line).ok());
}

TEST(RenderPreview, HugeCoordinatesRenderAndBeyondAnyCrsAreRefused) {
  PreviewInput far = TwoDrones();
  for (auto& r : far.routes) {
    for (auto& p : r.points) p.position += Vec2(9e8, -9e8);
    *r.home += Vec2(9e8, -9e8);
  }
  auto png = RenderPreview(far, {.width_px = 400, .height_px = 300});
  ASSERT_TRUE(png.ok()) << png.status();
  // Same picture as near the origin: only differences matter.
  EXPECT_EQ(*png,
            *RenderPreview(TwoDrones(), {.width_px = 400, .height_px = 300}));

  PreviewInput bad = TwoDrones();
  bad.routes[0].points[1].position.x() = 2e9;
  EXPECT_THAT(RenderPreview(bad),
              StatusIs(absl::StatusCode::kInvalidArgument, _));
  bad.routes[0].points[1].position.x() = std::nan("");
  EXPECT_THAT(RenderPreview(bad),
              StatusIs(absl::StatusCode::kInvalidArgument, _));
  PreviewInput inf;
  inf.footprint_fill.push_back({Vec2(0, 0), Vec2(1, 0), Vec2(0, HUGE_VAL)});
  EXPECT_THAT(RenderPreview(inf),
              StatusIs(absl::StatusCode::kInvalidArgument, _));
}

// Scene geometry far outside the fitted map (a city model much larger than
// the mission) is clipped before Cairo's fixed-point device space sees it:
// the map around the route stays intact.
TEST(RenderPreview, FarAwayFootprintsAreClippedNotWrapped) {
  PreviewInput in = TwoDrones();
  const Vec2 o(84900, 447500);
  // A footprint covering the whole mission and reaching 1e8 m away.
  in.footprint_fill.push_back({o + Vec2(-50, -50), o + Vec2(1e8, -50),
                               o + Vec2(1e8, 1e8), o + Vec2(-50, 1e8)});
  in.footprint_outline.push_back({o + Vec2(-50, -50), o + Vec2(1e8, -50)});
  auto frame = ComputePreviewFrame(in, {.width_px = 400, .height_px = 300});
  ASSERT_TRUE(frame.ok());
  auto png = RenderPreview(in, {.width_px = 400, .height_px = 300});
  ASSERT_TRUE(png.ok());
  Decoded img(*png);
  // Inside the footprint, off the routes: footprint grey.
  const Vec2 inside = frame->ToPixel(o + Vec2(50, 60));
  EXPECT_TRUE(
      Near(img.At(static_cast<int>(inside.x()), static_cast<int>(inside.y())),
           {0xD4, 0xD4, 0xD4}, 6));
}

TEST(RenderPreview, RoisAndFootprintsAreDrawnWhereTheyAre) {
  PreviewInput in;
  in.crs = "EPSG:7415";
  // Two overlapping triangles with opposite orientations: the union must
  // fill, the overlap included (winding +1 - 1 = 0 would leave it empty).
  in.footprint_fill.push_back({Vec2(0, 0), Vec2(40, 0), Vec2(40, 40)});
  in.footprint_fill.push_back({Vec2(0, 0), Vec2(0, 40), Vec2(40, 0)});
  // The map is fitted to the mission: a viewpoint keeps the footprint in.
  in.viewpoints.push_back({Vec2(0, 0), -1});
  PreviewRoi roi;
  roi.rings.push_back({Vec2(60, 0), Vec2(100, 0), Vec2(100, 40), Vec2(60, 40)});
  in.rois.push_back(roi);
  PreviewOptions o{.width_px = 600, .height_px = 400};
  auto frame = ComputePreviewFrame(in, o);
  ASSERT_TRUE(frame.ok());
  auto png = RenderPreview(in, o);
  ASSERT_TRUE(png.ok());
  Decoded img(*png);
  for (const Vec2& w : {Vec2(10, 25), Vec2(35, 20), Vec2(20, 8)}) {
    const Vec2 px = frame->ToPixel(w);
    EXPECT_TRUE(Near(img.At(static_cast<int>(px.x()), static_cast<int>(px.y())),
                     {0xD4, 0xD4, 0xD4}, 6))
        << w.transpose();
  }
  // The ROI is hatched: dark and light pixels both occur inside it.
  int dark = 0, light = 0;
  for (double x = 65; x < 95; x += 0.5) {
    const Vec2 px = frame->ToPixel(Vec2(x, 20));
    const Rgb c = img.At(static_cast<int>(px.x()), static_cast<int>(px.y()));
    (c.r < 160 ? dark : light) += 1;
  }
  EXPECT_GT(dark, 3);
  EXPECT_GT(light, 3);
}

TEST(RenderPreview, ManyDronesCycleThePaletteWithDashes) {
  PreviewInput in;
  for (int k = 0; k < 20; ++k) {
    in.routes.push_back(
        Route(k, {Vec2(0, k * 10), Vec2(200, k * 10), Vec2(200, k * 10 + 5)}));
  }
  auto png = RenderPreview(in, {.width_px = 800, .height_px = 600});
  ASSERT_TRUE(png.ok()) << png.status();
  EXPECT_EQ(DroneColour(8), DroneColour(0));
  EXPECT_EQ(PaletteCycle(8), 1);
  EXPECT_EQ(PaletteCycle(7), 0);
}

TEST(RenderPreview, RefusesHostileSizesAndOptions) {
  for (const auto& [w, h] :
       {std::pair{0, 100}, std::pair{100, -1}, std::pair{100000, 100},
        std::pair{31, 31}, std::pair{8193, 64}}) {
    EXPECT_THAT(RenderPreview(TwoDrones(), {.width_px = w, .height_px = h}),
                StatusIs(absl::StatusCode::kInvalidArgument, _))
        << w << "x" << h;
  }
  EXPECT_THAT(RenderPreview(TwoDrones(), {.margin_fraction = -1}),
              StatusIs(absl::StatusCode::kInvalidArgument, _));
  EXPECT_THAT(RenderPreview(TwoDrones(), {.min_extent_m = 0}),
              StatusIs(absl::StatusCode::kInvalidArgument, _));
  PreviewInput neg = TwoDrones();
  neg.routes[0].uav_index = -1;
  EXPECT_THAT(RenderPreview(neg),
              StatusIs(absl::StatusCode::kInvalidArgument, _));
}

TEST(NiceScaleLength, PicksOneTwoOrFiveTimesAPowerOfTen) {
  EXPECT_DOUBLE_EQ(NiceScaleLength(1), 1);
  EXPECT_DOUBLE_EQ(NiceScaleLength(1.9), 1);
  EXPECT_DOUBLE_EQ(NiceScaleLength(2), 2);
  EXPECT_DOUBLE_EQ(NiceScaleLength(4.99), 2);
  EXPECT_DOUBLE_EQ(NiceScaleLength(73), 50);
  EXPECT_DOUBLE_EQ(NiceScaleLength(100), 100);
  EXPECT_DOUBLE_EQ(NiceScaleLength(0.37), 0.2);
  EXPECT_DOUBLE_EQ(NiceScaleLength(12345), 10000);
  EXPECT_EQ(NiceScaleLength(0), 0);
  EXPECT_EQ(NiceScaleLength(-3), 0);
}

TEST(ScaleBarLabel, MetresAndKilometres) {
  EXPECT_EQ(ScaleBarLabel(20), "20 m");
  EXPECT_EQ(ScaleBarLabel(500), "500 m");
  EXPECT_EQ(ScaleBarLabel(1000), "1 km");
  EXPECT_EQ(ScaleBarLabel(20000), "20 km");
  EXPECT_EQ(ScaleBarLabel(0.5), "50 cm");
}

TEST(DronePalette, IsTheDocumentedOkabeItoOrder) {
  EXPECT_EQ(kDronePalette[0].hex, "#0072B2");
  EXPECT_EQ(kDronePalette[1].hex, "#D55E00");
  EXPECT_EQ(kDronePalette[2].hex, "#009E73");
  for (const auto& e : kDronePalette) {
    char hex[8];
    std::snprintf(hex, sizeof hex, "#%02X%02X%02X", e.rgb.r, e.rgb.g, e.rgb.b);
    EXPECT_EQ(e.hex, hex) << e.name;
  }
  EXPECT_EQ(DroneColour(-3), DroneColour(0));
}

// The dashboard draws the same colours in the same order from its own
// copy (clients/dashboard/src/palette.json, "colours"); the two must not
// drift. Skipped in a tree without the dashboard.
TEST(DronePalette, EqualsTheDashboardsPaletteJson) {
  const std::string path =
      std::string(VANTAGE_SOURCE_DIR) + "/clients/dashboard/src/palette.json";
  std::ifstream in(path);
  if (!in) GTEST_SKIP() << "no " << path;
  const nlohmann::json j = nlohmann::json::parse(in, nullptr, false);
  ASSERT_TRUE(j.is_object() && j.contains("colours") && j["colours"].is_array())
      << path;
  ASSERT_EQ(j["colours"].size(), kDronePalette.size());
  for (size_t i = 0; i < kDronePalette.size(); ++i) {
    EXPECT_TRUE(EqualsIgnoreCase(j["colours"][i].get<std::string>(),
                                 kDronePalette[i].hex))
        << "drone " << i << ": dashboard " << j["colours"][i] << ", preview "
        << kDronePalette[i].hex;
  }
}

}  // namespace
}  // namespace vantage::report
