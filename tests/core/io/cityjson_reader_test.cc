#include "core/io/cityjson_reader.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <map>
#include <sstream>

#include "tests/support/status_matchers.h"
#include "tests/support/temp_dir.h"

namespace vantage::io {
namespace {

using ::testing::HasSubstr;
using ::vantage::testing::SharedData;
using ::vantage::testing::StatusIs;

absl::StatusOr<CityModel> Parse(const std::string& text) {
  std::istringstream in(text);
  return ReadCityJson(in);
}

// Mesh check independent of the triangulator: per building, the triangle
// areas add up to the face areas (to 0.1 %: real faces are slightly
// non-planar, so 3D triangles are a little larger than the face measured on
// its mean plane; a missing or doubled triangle is far more), and every
// triangle index is valid.
void ExpectMeshedCorrectly(const CityModel& m, const std::string& file) {
  ASSERT_FALSE(m.buildings.empty()) << file;
  for (const auto& b : m.buildings) {
    double face_area = 0, tri_area = 0;
    for (const auto& f : b.faces) face_area += geometry::PolygonArea(f.polygon);
    for (size_t t = 0; t < b.mesh.triangles.size(); ++t) {
      for (int k = 0; k < 3; ++k) {
        ASSERT_GE(b.mesh.triangles[t][k], 0);
        ASSERT_LT(b.mesh.triangles[t][k], static_cast<int>(b.mesh.vertices.size()));
      }
      tri_area += b.mesh.Area(t);
    }
    EXPECT_NEAR(tri_area, face_area, 1e-3 * std::max(1.0, face_area)) << file << " " << b.id;
    EXPECT_EQ(b.face_of_triangle.size(), b.mesh.triangles.size());
  }
}

int CountFaces(const CityModel& m, SurfaceType t) {
  int n = 0;
  for (const auto& b : m.buildings) {
    for (const auto& f : b.faces) n += f.type == t;
  }
  return n;
}

TEST(ReadCityJson, LoadsEveryRealLod2Model) {
  struct Case {
    const char* file;
    const char* crs;
    size_t min_buildings;
  };
  for (const Case& c : {Case{"lod2/zurich_subset_lod2.city.json", "EPSG:2056", 100},
                        Case{"lod2/denhaag_subset_lod2.city.json", "", 5},
                        Case{"lod2/multi_lod_3dbag.city.json", "", 10},
                        Case{"lod2/rotterdam_subset_lod2.city.json", "", 16},
                        Case{"lod2/3dbag_delft_small.city.jsonl", "EPSG:7415", 3}}) {
    auto m = ReadCityJsonFile(SharedData(c.file));
    ASSERT_OK(m) << c.file;
    EXPECT_EQ(m->crs, c.crs) << c.file;
    EXPECT_GE(m->buildings.size(), c.min_buildings) << c.file;
    EXPECT_GT(CountFaces(*m, SurfaceType::kRoof), 0) << c.file;
    EXPECT_GT(CountFaces(*m, SurfaceType::kWall), 0) << c.file;
    ExpectMeshedCorrectly(*m, c.file);
  }
}

TEST(ReadCityJson, ZurichKeepsItsSemantics) {
  auto m = ReadCityJsonFile(SharedData("lod2/zurich_subset_lod2.city.json"));
  ASSERT_OK(m);
  EXPECT_EQ(m->object_counts["Building"], 49);
  EXPECT_EQ(m->object_counts["BuildingPart"], 161);
  EXPECT_EQ(CountFaces(*m, SurfaceType::kRoof), 644);
  EXPECT_EQ(CountFaces(*m, SurfaceType::kWall), 1340);
  for (const auto& b : m->buildings) {
    if (b.type == "BuildingPart") {
      EXPECT_FALSE(b.parent_id.empty());
    }
  }
}

TEST(ReadCityJson, PicksTheRequestedLod) {
  auto hi = ReadCityJsonFile(SharedData("lod2/multi_lod_3dbag.city.json"));
  ASSERT_OK(hi);
  for (const auto& b : hi->buildings) EXPECT_EQ(b.lod, "2.2");
  CityJsonOptions o;
  o.lod = "1.2";
  auto lo = ReadCityJsonFile(SharedData("lod2/multi_lod_3dbag.city.json"), o);
  ASSERT_OK(lo);
  for (const auto& b : lo->buildings) EXPECT_EQ(b.lod, "1.2");
}

TEST(ReadCityJson, InfersRoofsOfTheDelftLod1Model) {
  auto m = ReadCityJsonFile(SharedData("ahn3-delft/delft_lod1.city.json"));
  ASSERT_OK(m);
  EXPECT_EQ(m->crs, "EPSG:7415");
  EXPECT_EQ(m->buildings.size(), 160u);
  EXPECT_EQ(m->object_counts["Road"], 143);
  for (const auto& b : m->buildings) {
    // 3dfier's LoD1 solids have roof and wall triangles, no bottom.
    int roofs = 0, walls = 0;
    for (const auto& f : b.faces) {
      EXPECT_FALSE(f.semantic);
      roofs += f.type == SurfaceType::kRoof;
      walls += f.type == SurfaceType::kWall;
    }
    EXPECT_GE(roofs, 1) << b.id;
    EXPECT_GE(walls, 3) << b.id;
  }
  ExpectMeshedCorrectly(*m, "delft");
  EXPECT_NEAR(m->bbox.min.x(), 84800, 200);
}

TEST(ReadCityJson, RejectsMalformedInput) {
  EXPECT_THAT(Parse(""), StatusIs(absl::StatusCode::kInvalidArgument, HasSubstr("empty")));
  EXPECT_THAT(Parse("{"), StatusIs(absl::StatusCode::kInvalidArgument, HasSubstr("byte offset")));
  EXPECT_THAT(Parse(R"({"type":"FeatureCollection"})"),
              StatusIs(absl::StatusCode::kInvalidArgument, HasSubstr("not a CityJSON")));
  EXPECT_THAT(Parse(R"({"type":"CityJSON","version":"0.9","CityObjects":{},"vertices":[]})"),
              StatusIs(absl::StatusCode::kInvalidArgument, HasSubstr("version '0.9'")));
  EXPECT_THAT(Parse(R"({"type":"CityJSON","version":"2.0","CityObjects":{}})"),
              StatusIs(absl::StatusCode::kInvalidArgument, HasSubstr("vertices")));
  EXPECT_THAT(Parse(R"({"type":"CityJSON","version":"2.0","vertices":[[0,0,0],[1,0,0],[1,1,0]],
      "CityObjects":{"b":{"type":"Building","geometry":[{"type":"MultiSurface","lod":"2",
      "boundaries":[[[0,1,7]]]}]}}})"),
              StatusIs(absl::StatusCode::kInvalidArgument, HasSubstr("vertex index 7 out of range")));
  EXPECT_THAT(Parse(R"({"type":"CityJSON","version":"2.0","vertices":[[0,0,"a"]],"CityObjects":{}})"),
              StatusIs(absl::StatusCode::kInvalidArgument, HasSubstr("vertices[0]")));
  EXPECT_THAT(Parse(R"({"type":"CityJSON","version":"2.0","vertices":[],"CityObjects":{"x":{}}})"),
              StatusIs(absl::StatusCode::kInvalidArgument, HasSubstr("without a type")));
}

TEST(ReadCityJson, AppliesTheTransform) {
  auto m = Parse(R"({"type":"CityJSON","version":"1.1",
      "transform":{"scale":[0.01,0.01,0.01],"translate":[1000,2000,3]},
      "vertices":[[0,0,0],[100,0,0],[100,100,0],[0,100,0]],
      "metadata":{"referenceSystem":"https://www.opengis.net/def/crs/EPSG/0/28992"},
      "CityObjects":{"b":{"type":"Building","geometry":[{"type":"MultiSurface","lod":"2",
      "boundaries":[[[0,1,2,3]]],"semantics":{"surfaces":[{"type":"RoofSurface"}],"values":[0]}}]}}})");
  ASSERT_OK(m);
  EXPECT_EQ(m->crs, "EPSG:28992");
  ASSERT_EQ(m->buildings.size(), 1u);
  EXPECT_TRUE(m->buildings[0].faces[0].semantic);
  EXPECT_EQ(m->buildings[0].faces[0].type, SurfaceType::kRoof);
  EXPECT_TRUE(m->bbox.max.isApprox(Eigen::Vector3d(1001, 2001, 3)));
}

TEST(CrsFromReferenceSystem, ParsesCommonForms) {
  EXPECT_EQ(CrsFromReferenceSystem("https://www.opengis.net/def/crs/EPSG/0/7415"), "EPSG:7415");
  EXPECT_EQ(CrsFromReferenceSystem("urn:ogc:def:crs:EPSG::2056"), "EPSG:2056");
  EXPECT_EQ(CrsFromReferenceSystem("EPSG:28992"), "EPSG:28992");
  EXPECT_EQ(CrsFromReferenceSystem("local"), "");
}

}  // namespace
}  // namespace vantage::io
