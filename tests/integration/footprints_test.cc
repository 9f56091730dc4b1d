// SceneService.GetSceneFootprints through a real vantaged (issue 11: the
// dashboard's map shows the scenes' own footprints): the Delft city model
// (one feature per building, areas checked against the ground triangles
// of the file read here independently), a mesh, a point cloud (the
// covered area, checked by point-in-polygon against where the points
// are), waypoints and cameras; max_features truncation, simplification,
// the cache, unknown ids and bad arguments.

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <array>
#include <chrono>
#include <cmath>
#include <nlohmann/json.hpp>
#include <set>
#include <sstream>

#include "tests/integration/daemon_test.h"

namespace vantage::testing {
namespace {

using ::testing::HasSubstr;
using Json = nlohmann::json;

// Shoelace, an oracle of its own (no vantage geometry code).
double RingArea(const v1::PlanRing& r) {
  double a = 0;
  const int n = r.x_size();
  for (int i = 0; i < n; ++i) {
    const int j = (i + 1) % n;
    a += r.x(i) * r.y(j) - r.x(j) * r.y(i);
  }
  return a / 2;
}

double FootprintArea(const v1::SceneFootprint& f) {
  double a = 0;
  for (const auto& p : f.polygons()) {
    for (const auto& r : p.rings()) a += RingArea(r);
  }
  return a;
}

bool InRing(const v1::PlanRing& r, double x, double y) {
  bool in = false;
  const int n = r.x_size();
  for (int i = 0, j = n - 1; i < n; j = i++) {
    if ((r.y(i) > y) != (r.y(j) > y) &&
        x < (r.x(j) - r.x(i)) * (y - r.y(i)) / (r.y(j) - r.y(i)) + r.x(i))
      in = !in;
  }
  return in;
}

bool Covers(const v1::SceneFootprint& f, double x, double y) {
  bool in = false;
  for (const auto& p : f.polygons()) {
    for (const auto& r : p.rings()) in ^= InRing(r, x, y);
  }
  return in;
}

// Per building of a CityJSON file, the plan area of its surfaces facing
// down (the LoD1 solids' ground), or facing up for a building without any
// (a few Delft sheds are stored without a floor), from the JSON itself.
std::map<std::string, double> GroundAreas(const std::string& text) {
  const Json doc = Json::parse(text);
  const auto& s = doc["transform"]["scale"];
  const auto& t = doc["transform"]["translate"];
  const auto& v = doc["vertices"];
  const auto xyz = [&](int i) {
    return std::array<double, 3>{
        v[i][0].get<double>() * s[0].get<double>() + t[0].get<double>(),
        v[i][1].get<double>() * s[1].get<double>() + t[1].get<double>(),
        v[i][2].get<double>() * s[2].get<double>() + t[2].get<double>()};
  };
  std::map<std::string, double> out;
  for (const auto& [id, obj] : doc["CityObjects"].items()) {
    if (obj["type"] != "Building") continue;
    double down = 0, up = 0;
    for (const auto& g : obj["geometry"]) {
      for (const auto& shell : g["boundaries"]) {
        for (const auto& surface : shell) {
          const auto& ring = surface[0];
          // Newell's normal: z = twice the signed plan area.
          double nz = 0, len2 = 0;
          std::array<double, 3> n{0, 0, 0};
          for (size_t k = 0; k < ring.size(); ++k) {
            const auto a = xyz(ring[k]);
            const auto b = xyz(ring[(k + 1) % ring.size()]);
            n[0] += (a[1] - b[1]) * (a[2] + b[2]);
            n[1] += (a[2] - b[2]) * (a[0] + b[0]);
            n[2] += (a[0] - b[0]) * (a[1] + b[1]);
          }
          nz = n[2];
          len2 = n[0] * n[0] + n[1] * n[1] + n[2] * n[2];
          if (len2 > 0 && nz < -0.5 * std::sqrt(len2)) down += -nz / 2;
          if (len2 > 0 && nz > 0.5 * std::sqrt(len2)) up += nz / 2;
        }
      }
    }
    out[id] = down > 0 ? down : up;
  }
  return out;
}

// The plan area of an OBJ's faces facing up (normal z > 0.05 of its
// length), fan-triangulated, from the text itself.
double UpFacingArea(const std::string& text) {
  std::istringstream in(text);
  std::vector<std::array<double, 3>> v;
  std::string line;
  double area = 0;
  while (std::getline(in, line)) {
    std::istringstream ls(line);
    std::string tag;
    ls >> tag;
    if (tag == "v") {
      std::array<double, 3> p{};
      ls >> p[0] >> p[1] >> p[2];
      v.push_back(p);
    } else if (tag == "f") {
      std::vector<int> idx;
      std::string tok;
      while (ls >> tok)
        idx.push_back(std::stoi(tok.substr(0, tok.find('/'))) - 1);
      for (size_t k = 1; k + 1 < idx.size(); ++k) {
        const auto& a = v[idx[0]];
        const auto& b = v[idx[k]];
        const auto& c = v[idx[k + 1]];
        const double u[3] = {b[0] - a[0], b[1] - a[1], b[2] - a[2]};
        const double w[3] = {c[0] - a[0], c[1] - a[1], c[2] - a[2]};
        const double n[3] = {u[1] * w[2] - u[2] * w[1],
                             u[2] * w[0] - u[0] * w[2],
                             u[0] * w[1] - u[1] * w[0]};
        const double len = std::sqrt(n[0] * n[0] + n[1] * n[1] + n[2] * n[2]);
        if (len > 0 && n[2] > 0.05 * len) area += n[2] / 2;
      }
    }
  }
  return area;
}

void ExpectInside(const v1::PlanRing& ring, const v1::BoundingBox& bb) {
  for (int i = 0; i < ring.x_size(); ++i) {
    EXPECT_GE(ring.x(i), bb.min().x() - 1e-6);
    EXPECT_LE(ring.x(i), bb.max().x() + 1e-6);
    EXPECT_GE(ring.y(i), bb.min().y() - 1e-6);
    EXPECT_LE(ring.y(i), bb.max().y() + 1e-6);
  }
}

class FootprintsTest : public DaemonTest {
 protected:
  void SetUp() override { StartDaemon({"--workers", "0"}); }

  v1::Scene Upload(const std::string& data, v1::SceneKind kind,
                   const std::string& crs, const std::string& name,
                   const std::string& format = "") {
    v1::Scene s;
    const grpc::Status st =
        client_->Upload(data, kind, crs, name, &s, 1 << 20, format);
    EXPECT_TRUE(st.ok()) << st.error_message();
    return s;
  }

  grpc::Status Footprints(const std::string& id,
                          v1::GetSceneFootprintsResponse* out,
                          int max_features = 0, double simplify_m = 0) {
    v1::GetSceneFootprintsRequest req;
    req.set_scene_id(id);
    req.set_max_features(max_features);
    req.set_simplify_m(simplify_m);
    grpc::ClientContext ctx;
    ctx.set_deadline(std::chrono::system_clock::now() +
                     std::chrono::seconds(60));
    out->Clear();
    return client_->scenes().GetSceneFootprints(&ctx, req, out);
  }
  // One call's milliseconds, printed for the record (docs/rest.md).
  double Timed(const std::string& id, v1::GetSceneFootprintsResponse* out) {
    const auto t0 = std::chrono::steady_clock::now();
    EXPECT_TRUE(Footprints(id, out).ok());
    return std::chrono::duration<double, std::milli>(
               std::chrono::steady_clock::now() - t0)
        .count();
  }
};

TEST_F(FootprintsTest, CityModelHasOneFootprintPerBuildingWithItsGroundArea) {
  const std::string text =
      ReadFile(SharedData("ahn3-delft/delft_lod1.city.json"));
  const v1::Scene city =
      Upload(text, v1::SCENE_KIND_CITY_MODEL, "EPSG:7415", "delft.city.json");
  v1::GetSceneFootprintsResponse r;
  const double first_ms = Timed(city.id(), &r);
  EXPECT_EQ(r.scene_id(), city.id());
  EXPECT_EQ(r.kind(), v1::SCENE_KIND_CITY_MODEL);
  EXPECT_EQ(r.crs(), "EPSG:7415");
  EXPECT_EQ(r.source(), v1::FOOTPRINT_SOURCE_BUILDINGS);
  // The sample's 160 buildings (docs: shared/data/README.md), as the
  // scene's stats count them.
  EXPECT_EQ(r.footprints_size(), 160);
  EXPECT_EQ(r.feature_count(), 160);
  EXPECT_EQ(r.total_feature_count(), city.stats().element_count());
  EXPECT_FALSE(r.truncated());

  const auto ground = GroundAreas(text);
  ASSERT_EQ(ground.size(), 160u);
  std::set<std::string> ids;
  int64_t vertices = 0;
  const auto& bb = city.stats().bbox();
  for (const auto& f : r.footprints()) {
    ids.insert(f.id());
    ASSERT_EQ(f.geometry(), v1::FOOTPRINT_GEOMETRY_POLYGON) << f.id();
    ASSERT_GE(f.polygons_size(), 1) << f.id();
    for (const auto& p : f.polygons()) {
      EXPECT_GT(RingArea(p.rings(0)), 0) << f.id() << " outer ring not CCW";
      for (int k = 1; k < p.rings_size(); ++k)
        EXPECT_LT(RingArea(p.rings(k)), 0) << f.id() << " hole not CW";
      for (const auto& ring : p.rings()) {
        vertices += ring.x_size();
        ExpectInside(ring, bb);
      }
    }
    ASSERT_TRUE(ground.count(f.id())) << f.id();
    const double want = ground.at(f.id());
    EXPECT_NEAR(FootprintArea(f), want, 1e-3 * want + 0.01) << f.id();
  }
  EXPECT_EQ(ids.size(), 160u);
  EXPECT_EQ(r.vertex_count(), vertices);

  // The second answer comes from the cache: the same, and the payload
  // was read once (one log line).
  v1::GetSceneFootprintsResponse again;
  const double cached_ms = Timed(city.id(), &again);
  EXPECT_EQ(again.SerializeAsString(), r.SerializeAsString());
  const std::string log = daemon_->Log();
  const std::string line = "scene " + city.id() + ": 160 footprints in";
  EXPECT_NE(log.find(line), std::string::npos) << log;
  EXPECT_EQ(log.find(line, log.find(line) + 1), std::string::npos) << log;
  std::cout << "Delft city model footprints: " << first_ms << " ms, cached "
            << cached_ms << " ms\n";
}

TEST_F(FootprintsTest, MaxFeaturesTruncatesAndSimplifyDropsVertices) {
  const v1::Scene city =
      Upload(ReadFile(SharedData("ahn3-delft/delft_lod1.city.json")),
             v1::SCENE_KIND_CITY_MODEL, "EPSG:7415", "delft.city.json");
  v1::GetSceneFootprintsResponse all, ten, simple;
  ASSERT_TRUE(Footprints(city.id(), &all).ok());
  ASSERT_TRUE(Footprints(city.id(), &ten, 10).ok());
  EXPECT_EQ(ten.footprints_size(), 10);
  EXPECT_EQ(ten.feature_count(), 10);
  EXPECT_EQ(ten.total_feature_count(), 160);
  EXPECT_TRUE(ten.truncated());
  for (int i = 0; i < 10; ++i)
    EXPECT_EQ(ten.footprints(i).id(), all.footprints(i).id());
  ASSERT_TRUE(Footprints(city.id(), &simple, 0, 2.0).ok());
  EXPECT_EQ(simple.footprints_size(), 160);
  EXPECT_FALSE(simple.truncated());
  EXPECT_LT(simple.vertex_count(), all.vertex_count());
  // A 2 m tolerance moves an outline by at most 2 m: the area of each
  // building changes by at most its perimeter times that.
  for (int i = 0; i < 160; ++i) {
    const auto& a = all.footprints(i);
    const auto& b = simple.footprints(i);
    ASSERT_EQ(a.id(), b.id());
    double perimeter = 0;
    for (const auto& p : a.polygons()) {
      for (const auto& r : p.rings()) {
        for (int k = 0; k < r.x_size(); ++k) {
          const int j = (k + 1) % r.x_size();
          perimeter += std::hypot(r.x(j) - r.x(k), r.y(j) - r.y(k));
        }
      }
    }
    EXPECT_NEAR(FootprintArea(b), FootprintArea(a), 2.0 * perimeter) << a.id();
  }
}

TEST_F(FootprintsTest, MeshSilhouettePerPart) {
  // Two closed boxes as OBJ (outward winding): 10 x 6 m and 2 x 2 m.
  std::ostringstream obj;
  int base = 0;
  const auto box = [&](double x0, double y0, double x1, double y1, double h) {
    for (double z : {0.0, h}) {
      obj << "v " << x0 << " " << y0 << " " << z << "\nv " << x1 << " " << y0
          << " " << z << "\nv " << x1 << " " << y1 << " " << z << "\nv " << x0
          << " " << y1 << " " << z << "\n";
    }
    const auto f = [&](int a, int b, int c, int d) {
      obj << "f " << base + a << " " << base + b << " " << base + c << " "
          << base + d << "\n";
    };
    f(5, 6, 7, 8);  // roof, up
    f(1, 4, 3, 2);  // floor, down
    f(1, 2, 6, 5);
    f(2, 3, 7, 6);
    f(3, 4, 8, 7);
    f(4, 1, 5, 8);
    base += 8;
  };
  box(85000, 447000, 85010, 447006, 8);
  box(85020, 447000, 85022, 447002, 3);
  const v1::Scene mesh =
      Upload(obj.str(), v1::SCENE_KIND_MESH, "EPSG:28992", "boxes.obj", "obj");
  v1::GetSceneFootprintsResponse r;
  ASSERT_TRUE(Footprints(mesh.id(), &r).ok());
  EXPECT_EQ(r.source(), v1::FOOTPRINT_SOURCE_MESH_SILHOUETTE);
  ASSERT_EQ(r.footprints_size(), 2);
  EXPECT_EQ(r.footprints(0).id(), "mesh/0");
  EXPECT_NEAR(FootprintArea(r.footprints(0)), 60, 1e-6);
  EXPECT_NEAR(FootprintArea(r.footprints(1)), 4, 1e-6);
  EXPECT_TRUE(Covers(r.footprints(0), 85005, 447003));
  EXPECT_FALSE(Covers(r.footprints(0), 85015, 447003));

  // The Delft model as a mesh (3dfier's OBJ: terrain, roads, water and
  // roofs facing up, consistently wound): the silhouette's area is the
  // area of those faces (they tile the plan), largest part first, inside
  // the bbox.
  const std::string text = ReadFile(SharedData("ahn3-delft/testarea_lod1.obj"));
  const v1::Scene delft =
      Upload(text, v1::SCENE_KIND_MESH, "EPSG:28992", "testarea.obj", "obj");
  ASSERT_TRUE(Footprints(delft.id(), &r).ok());
  EXPECT_EQ(r.source(), v1::FOOTPRINT_SOURCE_MESH_SILHOUETTE);
  ASSERT_GE(r.footprints_size(), 1);
  const auto& bb = delft.stats().bbox();
  double area = 0;
  for (int i = 0; i < r.footprints_size(); ++i) {
    const auto& f = r.footprints(i);
    area += FootprintArea(f);
    if (i > 0) {
      EXPECT_LE(RingArea(f.polygons(0).rings(0)),
                RingArea(r.footprints(i - 1).polygons(0).rings(0)));
    }
    for (const auto& ring : f.polygons(0).rings()) ExpectInside(ring, bb);
  }
  const double want = UpFacingArea(text);
  EXPECT_GT(want, 40000);
  EXPECT_NEAR(area, want, 1e-4 * want);
}

TEST_F(FootprintsTest, PointCloudCoverageFollowsThePoints) {
  // An L of points every 0.5 m (PLY ascii): [0,60] x [0,20] and
  // [0,20] x [20,60]; the square [20,60] x [20,60] has none.
  std::ostringstream pts;
  int n = 0;
  for (double x = 0; x <= 60; x += 0.5) {
    for (double y = 0; y <= 60; y += 0.5) {
      if (x > 20 && y > 20) continue;
      pts << 85000 + x << " " << 447000 + y << " 1\n";
      ++n;
    }
  }
  const std::string ply = "ply\nformat ascii 1.0\nelement vertex " +
                          std::to_string(n) +
                          "\nproperty float x\nproperty float y\nproperty "
                          "float z\nend_header\n" +
                          pts.str();
  // float x/y lose the centimetres at 85000 m; the coverage does not need
  // them.
  const v1::Scene cloud =
      Upload(ply, v1::SCENE_KIND_POINT_CLOUD, "EPSG:28992", "l.ply", "ply");
  v1::GetSceneFootprintsResponse r;
  ASSERT_TRUE(Footprints(cloud.id(), &r).ok());
  EXPECT_EQ(r.source(), v1::FOOTPRINT_SOURCE_POINT_COVERAGE);
  ASSERT_EQ(r.footprints_size(), 1);
  const auto& f = r.footprints(0);
  EXPECT_EQ(f.id(), "coverage");
  EXPECT_TRUE(Covers(f, 85010, 447010));
  EXPECT_TRUE(Covers(f, 85050, 447010));
  EXPECT_TRUE(Covers(f, 85010, 447050));
  EXPECT_FALSE(Covers(f, 85040, 447040));
  EXPECT_NEAR(FootprintArea(f), 2000, 400);

  // The AHN3 100 m crop: the covered area is nearly its whole bbox.
  const v1::Scene ahn =
      Upload(ReadFile(SharedData("ahn3-delft/ahn3_crop_84880_447480_100m.las")),
             v1::SCENE_KIND_POINT_CLOUD, "EPSG:28992", "ahn3.las", "las");
  ASSERT_TRUE(Footprints(ahn.id(), &r).ok());
  EXPECT_EQ(r.source(), v1::FOOTPRINT_SOURCE_POINT_COVERAGE);
  ASSERT_EQ(r.footprints_size(), 1);
  const auto& bb = ahn.stats().bbox();
  const double bbox_area =
      (bb.max().x() - bb.min().x()) * (bb.max().y() - bb.min().y());
  EXPECT_GT(FootprintArea(r.footprints(0)), 0.9 * bbox_area);
  EXPECT_LT(FootprintArea(r.footprints(0)), 1.1 * bbox_area);
}

TEST_F(FootprintsTest, WaypointsAreAPathAndCamerasPoints) {
  const std::string csv =
      ReadFile(RepoFile("data/demo/delft_roof_waypoints.csv"));
  const v1::Scene wp =
      Upload(csv, v1::SCENE_KIND_WAYPOINTS, "EPSG:7415", "roof.csv", "csv");
  v1::GetSceneFootprintsResponse r;
  ASSERT_TRUE(Footprints(wp.id(), &r).ok());
  EXPECT_EQ(r.source(), v1::FOOTPRINT_SOURCE_WAYPOINT_PATH);
  ASSERT_EQ(r.footprints_size(), 1);
  EXPECT_EQ(r.footprints(0).geometry(), v1::FOOTPRINT_GEOMETRY_LINE_STRING);
  EXPECT_EQ(r.footprints(0).path().x_size(), wp.stats().element_count());

  const v1::Scene cams = Upload(
      "id,x,y,z,yaw,pitch,roll\nimg-1,85000,447000,40,0,-90,0\n"
      "img-2,85010,447000,40,0,-90,0\nimg-3,85020,447005,40,90,-45,0\n",
      v1::SCENE_KIND_CAMERAS, "EPSG:28992", "cams.csv", "csv");
  ASSERT_TRUE(Footprints(cams.id(), &r).ok());
  EXPECT_EQ(r.source(), v1::FOOTPRINT_SOURCE_CAMERA_POSITIONS);
  ASSERT_EQ(r.footprints_size(), 3);
  EXPECT_EQ(r.footprints(2).id(), "img-3");
  EXPECT_EQ(r.footprints(2).geometry(), v1::FOOTPRINT_GEOMETRY_POINT);
  EXPECT_EQ(r.footprints(2).path().x(0), 85020);
  EXPECT_EQ(r.footprints(2).path().y(0), 447005);
}

TEST_F(FootprintsTest, UnknownSceneAndBadArguments) {
  v1::GetSceneFootprintsResponse r;
  const grpc::Status missing = Footprints("scn-nope", &r);
  EXPECT_EQ(missing.error_code(), grpc::StatusCode::NOT_FOUND);
  EXPECT_EQ(DetailsOf(missing).reason, "SCENE_NOT_FOUND");
  const v1::Scene wp =
      Upload(ReadFile(RepoFile("data/demo/delft_roof_waypoints.csv")),
             v1::SCENE_KIND_WAYPOINTS, "EPSG:7415", "roof.csv", "csv");
  for (const int max : {-1, 20001}) {
    const grpc::Status st = Footprints(wp.id(), &r, max);
    EXPECT_EQ(st.error_code(), grpc::StatusCode::INVALID_ARGUMENT) << max;
    EXPECT_THAT(st.error_message(), HasSubstr("0..20000"));
    ASSERT_EQ(DetailsOf(st).field_violations.size(), 1u);
    EXPECT_EQ(DetailsOf(st).field_violations[0].first, "max_features");
  }
  for (const double tol : {-1.0, 101.0, std::nan(""), HUGE_VAL}) {
    const grpc::Status st = Footprints(wp.id(), &r, 0, tol);
    EXPECT_EQ(st.error_code(), grpc::StatusCode::INVALID_ARGUMENT) << tol;
    EXPECT_THAT(st.error_message(), HasSubstr("simplify_m"));
  }
  // The limits are inclusive.
  EXPECT_TRUE(Footprints(wp.id(), &r, 20000, 100).ok());
}

}  // namespace
}  // namespace vantage::testing
