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

std::string Write(const TempDir& dir, const std::string& name,
                  const std::string& bytes) {
  const std::string path = dir.File(name);
  std::ofstream(path, std::ios::binary) << bytes;
  return path;
}

TEST(IngestScene, CameraPosesReportCountAndBbox) {
  TempDir dir;
  const std::string path =
      Write(dir, "prior.csv",
            "id,x,y,z,omega,phi,kappa,focal_mm,pixel_um,width_px,height_px\n"
            "a,85000,447000,120,0,0,0,8.8,2.41,5472,3648\n"
            "b,85010,447020,118,10,-5,90,,,,\n"
            "c,84990,447010,125,0,45,0,,,,\n");
  auto r = IngestScene(storage::SceneKind::kCameras, "", path, path);
  ASSERT_TRUE(r.ok()) << r.status();
  EXPECT_EQ(r->format, "csv");
  EXPECT_EQ(r->file_crs, "");  // the declared CRS applies
  EXPECT_EQ(r->stats.element_count(), 3);
  EXPECT_EQ(r->stats.counts().at("cameras"), 3);
  EXPECT_EQ(r->stats.counts().at("with_intrinsics"), 1);
  EXPECT_DOUBLE_EQ(r->stats.bbox().min().x(), 84990);
  EXPECT_DOUBLE_EQ(r->stats.bbox().max().y(), 447020);
  EXPECT_DOUBLE_EQ(r->stats.bbox().max().z(), 125);
  EXPECT_OK(Check("EPSG:28992", *r));

  // A Metashape export as .txt, and a name without an extension sniffed by
  // its header.
  const std::string txt =
      Write(dir, "cams.txt",
            "# Cameras (1)\n# PhotoID, X, Y, Z, Omega, Phi, Kappa\n"
            "IMG_1.JPG\t1\t2\t3\t0\t0\t0\n");
  r = IngestScene(storage::SceneKind::kCameras, "", "cams.txt", txt);
  ASSERT_TRUE(r.ok()) << r.status();
  EXPECT_EQ(r->format, "txt");
  r = IngestScene(storage::SceneKind::kCameras, "", "upload", txt);
  ASSERT_TRUE(r.ok()) << r.status();
  EXPECT_EQ(r->format, "csv");
}

TEST(IngestScene, HostileCameraPosesAreInvalidArgumentNamingTheLine) {
  TempDir dir;
  struct Case {
    const char* what;
    std::string bytes;
    const char* message;
  };
  const std::string head = "id,x,y,z,yaw,pitch,roll\n";
  for (const Case& c : {
           Case{"truncated row", head + "a,1,2,3,0,-90,0\nb,1,2", "line 3"},
           Case{"non-numeric", head + "a,1,2,3,0,-90,0\nb,1,x,3,0,-90,0\n",
                "line 3, column 3"},
           Case{"nan", head + "a,nan,2,3,0,-90,0\n", "line 2, column 2"},
           Case{"huge", head + "a,1e200,2,3,0,-90,0\n", "line 2, column 2"},
           Case{"duplicate id", head + "a,1,2,3,0,-90,0\na,1,2,3,0,-90,0\n",
                "line 3, column 1"},
           Case{"overlong line", head + std::string(10000, '1') + "\n",
                "line 2"},
           Case{"header only", head, "no camera poses"},
           Case{"empty", "", "no header"},
           Case{"binary", std::string("\x89PNG\r\n\x1a\n\0\0\0\rIHDR", 16),
                "lacks column"},
       }) {
    SCOPED_TRACE(c.what);
    const std::string path = Write(dir, "h.csv", c.bytes);
    EXPECT_THAT(
        IngestScene(storage::SceneKind::kCameras, "", path, path),
        StatusIs(absl::StatusCode::kInvalidArgument, HasSubstr(c.message)));
  }
  // A format that is not a camera-pose format, and an upload whose name
  // and head say nothing.
  const std::string path = Write(dir, "c.csv", head + "a,1,2,3,0,-90,0\n");
  EXPECT_THAT(IngestScene(storage::SceneKind::kCameras, "las", path, path),
              StatusIs(absl::StatusCode::kInvalidArgument,
                       HasSubstr("not a cameras format")));
  const std::string blob = Write(dir, "blob", "\x01\x02garbage");
  EXPECT_THAT(IngestScene(storage::SceneKind::kCameras, "", "blob", blob),
              StatusIs(absl::StatusCode::kInvalidArgument,
                       HasSubstr("camera-pose file")));
  // The waypoint inference is untouched: a camera CSV uploaded as
  // waypoints is refused by the waypoint parser.
  EXPECT_THAT(IngestScene(storage::SceneKind::kWaypoints, "", path, path),
              StatusIs(absl::StatusCode::kInvalidArgument,
                       HasSubstr("unknown column 'id'")));
}

}  // namespace
}  // namespace vantage::server
