#include "core/io/cityjson_reader.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <fstream>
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
        ASSERT_LT(b.mesh.triangles[t][k],
                  static_cast<int>(b.mesh.vertices.size()));
      }
      tri_area += b.mesh.Area(t);
    }
    EXPECT_NEAR(tri_area, face_area, 1e-3 * std::max(1.0, face_area))
        << file << " " << b.id;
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
  for (const Case& c :
       {Case{"lod2/zurich_subset_lod2.city.json", "EPSG:2056", 100},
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
  EXPECT_THAT(Parse(""),
              StatusIs(absl::StatusCode::kInvalidArgument, HasSubstr("empty")));
  EXPECT_THAT(Parse("{"), StatusIs(absl::StatusCode::kInvalidArgument,
                                   HasSubstr("byte offset")));
  EXPECT_THAT(Parse(R"({"type":"FeatureCollection"})"),
              StatusIs(absl::StatusCode::kInvalidArgument,
                       HasSubstr("not a CityJSON")));
  EXPECT_THAT(
      Parse(
          R"({"type":"CityJSON","version":"0.9","CityObjects":{},"vertices":[]})"),
      StatusIs(absl::StatusCode::kInvalidArgument, HasSubstr("version '0.9'")));
  EXPECT_THAT(
      Parse(R"({"type":"CityJSON","version":"2.0","CityObjects":{}})"),
      StatusIs(absl::StatusCode::kInvalidArgument, HasSubstr("vertices")));
  EXPECT_THAT(
      Parse(
          R"({"type":"CityJSON","version":"2.0","vertices":[[0,0,0],[1,0,0],[1,1,0]],
      "CityObjects":{"b":{"type":"Building","geometry":[{"type":"MultiSurface","lod":"2",
      "boundaries":[[[0,1,7]]]}]}}})"),
      StatusIs(absl::StatusCode::kInvalidArgument,
               HasSubstr("vertex index 7 out of range")));
  EXPECT_THAT(
      Parse(
          R"({"type":"CityJSON","version":"2.0","vertices":[[0,0,"a"]],"CityObjects":{}})"),
      StatusIs(absl::StatusCode::kInvalidArgument, HasSubstr("vertices[0]")));
  EXPECT_THAT(
      Parse(
          R"({"type":"CityJSON","version":"2.0","vertices":[],"CityObjects":{"x":{}}})"),
      StatusIs(absl::StatusCode::kInvalidArgument,
               HasSubstr("without a type")));
}

// A CityJSON 2.0 document around `objects` (the CityObjects value), with
// `vertices` and any `extra` top-level members.
std::string Doc(const std::string& objects,
                const std::string& vertices = "[[0,0,0],[1,0,0],[1,1,0]]",
                const std::string& extra = "") {
  return R"({"type":"CityJSON","version":"2.0",)" + extra + R"("vertices":)" +
         vertices + R"(,"CityObjects":)" + objects + "}";
}

// One Building "b1" with one geometry `geometry` (a JSON object body
// without braces).
std::string Building(const std::string& geometry) {
  return R"({"b1":{"type":"Building","geometry":[{)" + geometry + "}]}}";
}

// Runs the reader and turns an escaping exception into a status the
// matchers can show, so one bad case does not hide the rest of a table.
absl::StatusOr<CityModel> ParseNoThrow(const std::string& text,
                                       const CityJsonOptions& options = {}) {
  try {
    std::istringstream in(text);
    return ReadCityJson(in, options);
  } catch (const std::exception& e) {
    return absl::InternalError(std::string("threw: ") + e.what());
  }
}

TEST(ReadCityJson, RejectsHostileDocumentsWithoutThrowing) {
  const std::string ms = R"("type":"MultiSurface","lod":"2",)";
  const std::string solid = R"("type":"Solid","lod":"2",)";
  const std::string good_b = R"("boundaries":[[[0,1,2]]])";
  struct Case {
    std::string text;
    std::string message;
  };
  const std::vector<Case> cases = {
      // Top level.
      {R"({"type": 5})", "\"type\" must be \"CityJSON\""},
      {R"([1,2,3])", "not a CityJSON document"},
      {R"("CityJSON")", "not a CityJSON document"},
      {R"({"type":"CityJSON","version":2.0,"vertices":[],"CityObjects":{}})",
       "version: expected a string"},
      {R"({"type":"CityJSON","version":["2.0"],"vertices":[],"CityObjects":{}})",
       "version: expected a string"},
      {Doc("[]"), "CityObjects: expected an object"},
      {Doc("5"), "CityObjects: expected an object"},
      {Doc("{}", "[]", R"("metadata":{"referenceSystem":7415},)"),
       "metadata.referenceSystem: expected a string"},
      {Doc("{}", "[]", R"("metadata":{"crs":{"epsg":1e99}},)"),
       "metadata.crs.epsg"},
      {Doc("{}", "[]", R"("metadata":[],)"), "metadata: expected an object"},
      // Vertices.
      {Doc("{}", R"("abc")"), "vertices: expected an array"},
      {Doc("{}", R"({"a":1})"), "vertices: expected an array"},
      {Doc("{}", R"([["1","2","3"]])"), "vertices[0]"},
      {Doc("{}", R"([[0,0,0],[[1,2,3]]])"), "vertices[1]"},
      {Doc("{}", R"([[1,2]])"), "vertices[0]"},
      {Doc("{}", R"([[1,2,3,4]])"), "vertices[0]"},
      {Doc("{}", R"([5])"), "vertices[0]"},
      {Doc("{}", R"([[1,2,null]])"), "vertices[0]"},
      {Doc("{}", "[[1,2,1e400]]"), "number overflow"},
      {R"({"type":"CityJSON","version":"2.0","vertices":[],"vertices":[],)"
       R"("CityObjects":{}})",
       "duplicate \"vertices\""},
      // Transform.
      {Doc("{}", "[]", R"("transform":[1,2],)"), "transform"},
      {Doc("{}", "[]", R"("transform":{"scale":"x","translate":[0,0,0]},)"),
       "transform.scale"},
      {Doc("{}", "[]",
           R"("transform":{"scale":["a",1,1],"translate":[0,0,0]},)"),
       "transform.scale[0]"},
      {Doc("{}", "[]",
           R"("transform":{"scale":[1,1,1],"translate":[0,{},0]},)"),
       "transform.translate[1]"},
      {Doc("{}", "[]", R"("transform":{"scale":[0,1,1],"translate":[0,0,0]},)"),
       "transform.scale[0]"},
      {Doc("{}", "[[2000000000,0,0]]",
           R"("transform":{"scale":[1e300,1,1],"translate":[0,0,0]},)"),
       "vertices[0]: non-finite coordinate"},
      {Doc("{}", "[[1e308,0,0]]",
           R"("transform":{"scale":[1,1,1],"translate":[1e308,0,0]},)"),
       "vertices[0]: non-finite coordinate"},
      // CityObjects and their geometry.
      {Doc(R"({"b1":5})"), "CityObjects.b1: expected an object"},
      {Doc(R"({"b1":{"type":7}})"), "CityObjects.b1.type: expected a string"},
      {Doc(R"({"b1":{}})"), "CityObjects.b1: CityObject without a type"},
      {Doc(R"({"b1":{"type":"Building","geometry":{"type":"Solid"}}})"),
       "CityObjects.b1.geometry: expected an array"},
      {Doc(R"({"b1":{"type":"Building","geometry":[5]}})"),
       "CityObjects.b1.geometry[0]: expected an object"},
      {Doc(R"({"b1":{"type":"Building","geometry":[{"type":5}]}})"),
       "CityObjects.b1.geometry[0].type: expected a string"},
      {Doc(R"({"b1":{"type":"Building","parents":"x","geometry":[]}})"),
       "CityObjects.b1.parents"},
      {Doc(Building(ms + R"("boundaries":"abc")")),
       "CityObjects.b1.geometry[0].boundaries: expected an array"},
      {Doc(Building(ms + R"("boundaries":[5])")),
       "CityObjects.b1.geometry[0].boundaries[0]: expected a non-empty array "
       "of rings"},
      {Doc(Building(ms + R"("boundaries":[[[[0,1,2]]]])")),
       "CityObjects.b1.geometry[0].boundaries[0][0][0]: expected a vertex "
       "index"},
      {Doc(Building(solid + R"("boundaries":[[0,1,2]])")),
       "CityObjects.b1.geometry[0].boundaries[0][0]: expected a non-empty "
       "array of rings"},
      {Doc(Building(ms + R"("boundaries":[[[0,1,7]]])")),
       "vertex index 7 out of range"},
      {Doc(Building(ms + R"("boundaries":[[[0,1,-1]]])")),
       "vertex index -1 out of range"},
      {Doc(Building(ms + R"("boundaries":[[[0,1,1.5]]])")),
       "boundaries[0][0][2]: expected a vertex index"},
      {Doc(Building(ms + R"("boundaries":[[[0,1,"2"]]])")),
       "boundaries[0][0][2]: expected a vertex index"},
      {Doc(Building(ms + R"("boundaries":[[[0,1,18446744073709551615]]])")),
       "vertex index 18446744073709551615 out of range"},
      {Doc(Building(ms + R"("boundaries":[[[0,1,1e30]]])")),
       "boundaries[0][0][2]: expected a vertex index"},
      {Doc(Building(R"("type":"MultiSurface","lod":{"x":1},)" + good_b)),
       "CityObjects.b1.geometry[0].lod: expected a number or a string"},
      {Doc(Building(ms + good_b + R"(,"semantics":[1])")),
       "semantics: expected an object"},
      {Doc(Building(ms + good_b +
                    R"(,"semantics":{"surfaces":5,"values":[0]})")),
       "semantics.surfaces: expected an array"},
      {Doc(Building(ms + good_b +
                    R"(,"semantics":{"surfaces":[{"type":5}],"values":[0]})")),
       "semantics.surfaces[0].type: expected a string"},
      {Doc(Building(ms + good_b +
                    R"(,"semantics":{"surfaces":[{"type":"RoofSurface"}],)"
                    R"("values":"x"})")),
       "semantics.values: expected an array"},
      {Doc(Building(ms + good_b +
                    R"(,"semantics":{"surfaces":[{"type":"RoofSurface"}],)"
                    R"("values":[3]})")),
       "semantics.values[0]: surface index 3 out of range"},
      {Doc(Building(ms + good_b +
                    R"(,"semantics":{"surfaces":[{"type":"RoofSurface"}],)"
                    R"("values":[[0]]})")),
       "semantics.values[0]: expected a surface index"},
      // CityJSONSeq: the header line, then features.
      {Doc("{}", "[]") + "\n[1,2]\n" +
           R"({"type":"CityJSONFeature","CityObjects":{},"vertices":[]})",
       "line 2: expected a CityJSONFeature"},
      {Doc("{}", "[]") + "\n" + R"({"type":5,"CityObjects":{},"vertices":[]})" +
           "\n" +
           R"({"type":"CityJSONFeature","CityObjects":{},"vertices":[]})",
       "line 2: expected a CityJSONFeature"},
      {Doc("{}", "[]") + "\n" +
           R"({"type":"CityJSONFeature","CityObjects":[],"vertices":[]})",
       "line 2.CityObjects: expected an object"},
      {Doc("{}", "[]") + "\n" +
           R"({"type":"CityJSONFeature","CityObjects":{},"vertices":"v"})",
       "line 2.vertices: expected an array"},
      {R"({"type":"CityJSON","version":"2.0","transform":{"scale":[1,1,1],)"
       R"("translate":[0,0,0]},"CityObjects":{},"vertices":[]})"
       "\n"
       R"({"type":"CityJSONFeature","CityObjects":{},"vertices":[[1e400,0,0]]})",
       "line 2"},
  };
  for (const Case& c : cases) {
    const auto m = ParseNoThrow(c.text);
    EXPECT_THAT(
        m, StatusIs(absl::StatusCode::kInvalidArgument, HasSubstr(c.message)))
        << c.text << "\n  gave: " << m.status();
  }
}

TEST(ReadCityJson, RefusesDeepNestingWithoutExhaustingTheStack) {
  // 100k '[' alone, and balanced inside an attribute the reader never
  // looks at: both are refused before anything recurses over them.
  EXPECT_THAT(ParseNoThrow(std::string(100000, '[')),
              StatusIs(absl::StatusCode::kInvalidArgument, ::testing::_));
  const std::string deep = std::string(100000, '[') + std::string(100000, ']');
  EXPECT_THAT(ParseNoThrow(Doc(R"({"b1":{"type":"Building","attributes":)" +
                               deep + "}}")),
              StatusIs(absl::StatusCode::kInvalidArgument,
                       HasSubstr("nested deeper than")));
  // Real documents nest a dozen levels; 64 of attribute nesting is fine.
  EXPECT_OK(
      ParseNoThrow(Doc(R"({"b1":{"type":"Building","attributes":)" +
                       std::string(64, '[') + std::string(64, ']') + "}}")));
}

TEST(ReadCityJson, CapsTheDocumentSize) {
  CityJsonOptions o;
  o.max_document_bytes = 100;
  const std::string doc =
      Doc("{}", "[[0,0,0],[1,1,1],[2,2,2],[3,3,3],[4,4,4],[5,5,5]]");
  ASSERT_GT(doc.size(), 100u);
  EXPECT_THAT(ParseNoThrow(doc, o),
              StatusIs(absl::StatusCode::kResourceExhausted,
                       HasSubstr("max_document_bytes")));
  EXPECT_EQ(CityJsonOptions().max_document_bytes, size_t{512} << 20);
  // The file entry checks the size before reading anything.
  ::vantage::testing::TempDir dir;
  std::ofstream(dir.File("big.city.json")) << doc;
  EXPECT_THAT(ReadCityJsonFile(dir.File("big.city.json"), o),
              StatusIs(absl::StatusCode::kResourceExhausted,
                       HasSubstr("max_document_bytes")));
  o.max_document_bytes = doc.size();
  EXPECT_OK(ParseNoThrow(doc, o));
}

TEST(ReadCityJson, ReadsVerticesOnlyDocuments) {
  // The compact vertex path: every vertex counted, transform applied, and
  // members in any order (the transform after the vertices).
  auto m = ParseNoThrow(
      R"({"vertices":[[1,2,3],[4,5,6]],"CityObjects":{},"type":"CityJSON",)"
      R"("transform":{"scale":[0.5,0.5,0.5],"translate":[10,0,0]},)"
      R"("version":"1.1"})");
  ASSERT_OK(m);
  EXPECT_EQ(m->vertex_count, 2);
}

TEST(ReadCityJson, AppliesTheTransformWhenItFollowsTheVertices) {
  auto m = ParseNoThrow(
      R"({"type":"CityJSON","version":"1.1",
      "vertices":[[0,0,0],[100,0,0],[100,100,0],[0,100,0]],
      "CityObjects":{"b":{"type":"Building","geometry":[{"type":"MultiSurface",
      "lod":"2","boundaries":[[[0,1,2,3]]]}]}},
      "transform":{"scale":[0.01,0.01,0.01],"translate":[1000,2000,3]}})");
  ASSERT_OK(m);
  EXPECT_TRUE(m->bbox.max.isApprox(Eigen::Vector3d(1001, 2001, 3)));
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
  EXPECT_EQ(
      CrsFromReferenceSystem("https://www.opengis.net/def/crs/EPSG/0/7415"),
      "EPSG:7415");
  EXPECT_EQ(CrsFromReferenceSystem("urn:ogc:def:crs:EPSG::2056"), "EPSG:2056");
  EXPECT_EQ(CrsFromReferenceSystem("EPSG:28992"), "EPSG:28992");
  EXPECT_EQ(CrsFromReferenceSystem("local"), "");
}

}  // namespace
}  // namespace vantage::io
