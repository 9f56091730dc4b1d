#include "server/scene_ingest.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <fstream>
#include <iterator>

#include "core/common/status_reason.h"
#include "tests/support/las_vlr.h"
#include "tests/support/status_matchers.h"
#include "tests/support/temp_dir.h"

namespace vantage::server {
namespace {

using ::testing::AllOf;
using ::testing::HasSubstr;
using ::vantage::testing::SharedData;
using ::vantage::testing::StatusIs;
using ::vantage::testing::TempDir;

std::string Bytes(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  return std::string((std::istreambuf_iterator<char>(in)),
                     std::istreambuf_iterator<char>());
}

IngestResult Ingest(storage::SceneKind kind, const std::string& path) {
  auto r = IngestScene(kind, "", path, path);
  EXPECT_TRUE(r.ok()) << r.status();
  return r.ok() ? *r : IngestResult{};
}

absl::Status Check(const std::string& declared, const IngestResult& in) {
  return CheckDeclaredCrs(declared, in);
}

// Expects the refusal the API documents: INVALID_ARGUMENT, reason
// CRS_CONTRADICTS_FILE, both CRSs named.
void ExpectContradiction(const absl::Status& s, const std::string& declared,
                         const std::string& file_names) {
  EXPECT_THAT(s, StatusIs(absl::StatusCode::kInvalidArgument,
                          AllOf(HasSubstr(declared), HasSubstr(file_names))));
  EXPECT_EQ(ReasonOf(s), "CRS_CONTRADICTS_FILE") << s;
}

TEST(IngestScene, ReportsTheCrsTheFileStates) {
  EXPECT_EQ(Ingest(storage::SceneKind::kCityModel,
                   SharedData("ahn3-delft/delft_lod1.city.json"))
                .file_crs,
            "EPSG:7415");
  EXPECT_EQ(Ingest(storage::SceneKind::kCityModel,
                   SharedData("lod2/zurich_subset_lod2.city.json"))
                .file_crs,
            "EPSG:2056");
  EXPECT_THAT(Ingest(storage::SceneKind::kPointCloud,
                     SharedData("las-formats/1_4_w_evlr.las"))
                  .file_crs,
              HasSubstr("New Mexico Central (ftUS)"));
  EXPECT_EQ(Ingest(storage::SceneKind::kPointCloud,
                   SharedData("las-formats/simple1_4.las"))
                .file_crs.substr(0, 5),
            "EPSG:");  // GeoTIFF keys only
  EXPECT_EQ(Ingest(storage::SceneKind::kPointCloud,
                   SharedData("ahn3-delft/ahn3_crop_84880_447480_100m.las"))
                .file_crs,
            "");
}

TEST(IngestScene, ReadsOffAndPlyMeshes) {
  TempDir dir;
  const std::string off = dir.File("tet.off");
  std::ofstream(off) << "OFF\n4 4 0\n0 0 0\n10 0 0\n0 10 0\n0 0 5\n"
                        "3 0 2 1\n3 0 1 3\n3 1 2 3\n3 0 3 2\n";
  const IngestResult o = Ingest(storage::SceneKind::kMesh, off);
  EXPECT_EQ(o.format, "off");
  EXPECT_EQ(o.stats.element_count(), 4);
  EXPECT_EQ(o.stats.counts().at("vertices"), 4);
  EXPECT_EQ(o.stats.bbox().max().x(), 10);
  EXPECT_EQ(o.stats.bbox().max().z(), 5);
  // Sniffed from the first word when the name does not tell.
  auto sniffed = IngestScene(storage::SceneKind::kMesh, "", "upload", off);
  ASSERT_OK(sniffed);
  EXPECT_EQ(sniffed->format, "off");
  const std::string ply = dir.File("q.ply");
  std::ofstream(ply) << "ply\nformat ascii 1.0\nelement vertex 4\n"
                        "property float x\nproperty float y\nproperty float "
                        "z\nelement face 1\nproperty list uchar int "
                        "vertex_indices\nend_header\n0 0 0\n1 0 0\n1 1 0\n"
                        "0 1 0\n4 0 1 2 3\n";
  const IngestResult p = Ingest(storage::SceneKind::kMesh, ply);
  EXPECT_EQ(p.format, "ply");
  EXPECT_EQ(p.stats.counts().at("triangles"), 2);
  // OFF is no point cloud format; a broken OFF is refused with its line.
  EXPECT_THAT(IngestScene(storage::SceneKind::kPointCloud, "off", off, off),
              StatusIs(absl::StatusCode::kInvalidArgument,
                       HasSubstr("is not a point-cloud format")));
  const std::string bad = dir.File("bad.off");
  std::ofstream(bad) << "OFF\n3 1 0\n0 0 0\n1 0 0\n0 1 0\n3 0 1 7\n";
  EXPECT_THAT(IngestScene(storage::SceneKind::kMesh, "", bad, bad),
              StatusIs(absl::StatusCode::kInvalidArgument,
                       HasSubstr("line 6: vertex index '7' out of range")));
}

TEST(CheckDeclaredCrs, FilesWithoutACrsAcceptAnyDeclaration) {
  const IngestResult ahn =
      Ingest(storage::SceneKind::kPointCloud,
             SharedData("ahn3-delft/ahn3_crop_84880_447480_100m.las"));
  for (const char* crs : {"EPSG:28992", "EPSG:7415", "EPSG:2056", "LOCAL"})
    EXPECT_OK(Check(crs, ahn)) << crs;
  // A WKT record PROJ cannot read (this one holds "''") states nothing.
  const IngestResult warsaw =
      Ingest(storage::SceneKind::kPointCloud,
             SharedData("las-formats/warsaw_small.las"));
  EXPECT_OK(Check("EPSG:28992", warsaw));
}

TEST(CheckDeclaredCrs, CityJsonReferenceSystem) {
  const IngestResult delft =
      Ingest(storage::SceneKind::kCityModel,
             SharedData("ahn3-delft/delft_lod1.city.json"));
  EXPECT_OK(Check("EPSG:7415", delft));
  // RD New alone: the same horizontal CRS as RD New + NAP.
  EXPECT_OK(Check("EPSG:28992", delft));
  ExpectContradiction(Check("EPSG:2056", delft), "EPSG:2056", "EPSG:7415");
  const IngestResult seq =
      Ingest(storage::SceneKind::kCityModel,
             SharedData("lod2/3dbag_delft_small.city.jsonl"));
  EXPECT_OK(Check("EPSG:7415", seq));
  ExpectContradiction(Check("EPSG:4326", seq), "EPSG:4326", "EPSG:7415");
  const IngestResult zurich =
      Ingest(storage::SceneKind::kCityModel,
             SharedData("lod2/zurich_subset_lod2.city.json"));
  EXPECT_OK(Check("EPSG:2056", zurich));
  EXPECT_OK(Check("LOCAL", zurich));  // the client opts out of georeference
  ExpectContradiction(Check("EPSG:28992", zurich), "EPSG:28992 (Amersfoort",
                      "EPSG:2056 (CH1903+ / LV95)");
}

TEST(CheckDeclaredCrs, LasWktIsComparedByWhatItDoes) {
  const IngestResult nm = Ingest(storage::SceneKind::kPointCloud,
                                 SharedData("las-formats/1_4_w_evlr.las"));
  EXPECT_OK(Check("EPSG:2903", nm));
  ExpectContradiction(Check("EPSG:28992", nm), "EPSG:28992",
                      "New Mexico Central");
  // autzen-thin.las with the ESRI WKT of its projection: the EPSG code of
  // the same projection agrees, RD New does not.
  TempDir dir;
  const std::string path = dir.File("autzen.las");
  std::ofstream(path, std::ios::binary)
      << ::vantage::testing::WithProjectionVlr(
             Bytes(SharedData("las-formats/autzen-thin.las")), 2112,
             ::vantage::testing::kEsriOregonLambertFt);
  const IngestResult autzen = Ingest(storage::SceneKind::kPointCloud, path);
  EXPECT_OK(Check("EPSG:2994", autzen));
  ExpectContradiction(Check("EPSG:28992", autzen), "EPSG:28992",
                      "Oregon GIC Lambert (ft)");
  // The same projection in metres is another CRS: the corners are
  // 0.3 x 3 km apart.
  ExpectContradiction(Check("EPSG:2992", autzen), "EPSG:2992", "EPSG:2994");
}

// GeoTIFF keys are the fallback when there is no WKT.
TEST(CheckDeclaredCrs, LasGeoKeys) {
  const IngestResult keys = Ingest(storage::SceneKind::kPointCloud,
                                   SharedData("las-formats/simple1_4.las"));
  ASSERT_FALSE(keys.file_crs.empty());
  EXPECT_OK(Check(keys.file_crs, keys));
  ExpectContradiction(Check("EPSG:28992", keys), "EPSG:28992", keys.file_crs);
}

// Mission files (issue 8) state WGS84; the reference of their heights
// picks the 3D or compound variant. A projected declaration contradicts
// them (degrees read as metres land far apart).
TEST(CheckDeclaredCrs, MissionFormatsStateWgs84) {
  struct Case {
    const char* format;
    const char* file;
    const char* crs;
  };
  for (const Case& c :
       {Case{"qgc-plan", "formats/qgc-plan/qgroundcontrol_sample.plan",
             "EPSG:4326"},
        Case{"mavlink-wpl",
             "formats/mavlink-wpl/mavsdk__mission_planner_sample.txt",
             "EPSG:9707"},
        Case{"dji-wpml", "formats/dji-wpml/mapping3d.kmz", "EPSG:4979"},
        Case{"litchi-csv", "formats/litchi-csv/waypoints.csv", "EPSG:4326"}}) {
    SCOPED_TRACE(c.format);
    auto r = IngestScene(storage::SceneKind::kWaypoints, c.format,
                         SharedData(c.file), SharedData(c.file));
    ASSERT_TRUE(r.ok()) << r.status();
    EXPECT_EQ(r->file_crs, c.crs);
    EXPECT_GT(r->stats.element_count(), 0);
    EXPECT_OK(Check("EPSG:4326", *r));
    EXPECT_OK(Check("EPSG:4979", *r));
    ExpectContradiction(Check("EPSG:28992", *r), "EPSG:28992", c.crs);
  }
  // vantage's own CSV states nothing.
  EXPECT_EQ(Ingest(storage::SceneKind::kWaypoints,
                   std::string(VANTAGE_SOURCE_DIR) +
                       "/data/demo/delft_roof_waypoints.csv")
                .file_crs,
            "");
}

}  // namespace
}  // namespace vantage::server
