// Declared vs file CRS at upload, and CRS pairs at submit, against a real
// vantaged (issue 7, "CRS pairs").

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include "tests/integration/client.h"
#include "tests/integration/daemon_test.h"
#include "tests/support/las_vlr.h"
#include "tests/support/temp_dir.h"

namespace vantage::testing {
namespace {

using ::testing::AllOf;
using ::testing::HasSubstr;

class DeclaredCrs : public DaemonTest {
 protected:
  void SetUp() override { StartDaemon({"--workers", "0"}); }
  grpc::Status Upload(const std::string& data, v1::SceneKind kind,
                      const std::string& crs, const std::string& name) {
    v1::Scene scene;
    return client_->Upload(data, kind, crs, name, &scene, 1 << 20);
  }
  void ExpectContradiction(const grpc::Status& st, const std::string& declared,
                           const std::string& file) {
    EXPECT_EQ(st.error_code(), grpc::StatusCode::INVALID_ARGUMENT)
        << st.error_message();
    EXPECT_THAT(st.error_message(),
                AllOf(HasSubstr(declared), HasSubstr(file)));
    EXPECT_EQ(DetailsOf(st).reason, "CRS_CONTRADICTS_FILE");
  }
};

TEST_F(DeclaredCrs, CityJsonReferenceSystemMustAgree) {
  const std::string zurich =
      ReadFile(SharedData("lod2/zurich_subset_lod2.city.json"));
  ExpectContradiction(
      Upload(zurich, v1::SCENE_KIND_CITY_MODEL, "EPSG:28992", "z.city.json"),
      "EPSG:28992", "EPSG:2056");
  EXPECT_TRUE(
      Upload(zurich, v1::SCENE_KIND_CITY_MODEL, "EPSG:2056", "z.city.json")
          .ok());
  // 3D BAG's RD New + NAP, declared as RD New alone: the same horizontal
  // CRS.
  const std::string seq =
      ReadFile(SharedData("lod2/3dbag_delft_small.city.jsonl"));
  for (const char* crs : {"EPSG:7415", "EPSG:28992"}) {
    const auto st = Upload(seq, v1::SCENE_KIND_CITY_MODEL, crs, "b.jsonl");
    EXPECT_TRUE(st.ok()) << crs << ": " << st.error_message();
  }
  ExpectContradiction(
      Upload(seq, v1::SCENE_KIND_CITY_MODEL, "EPSG:2056", "b.jsonl"),
      "EPSG:2056", "EPSG:7415");
}

TEST_F(DeclaredCrs, LasWktIsComparedByWhatItDoes) {
  // autzen-thin.las in Oregon Lambert feet, with the ESRI WKT of that
  // projection (the shipped copy carries no CRS record; see las_vlr.h).
  const std::string plain = ReadFile(SharedData("las-formats/autzen-thin.las"));
  const std::string wkt = WithProjectionVlr(plain, 2112, kEsriOregonLambertFt);
  ExpectContradiction(
      Upload(wkt, v1::SCENE_KIND_POINT_CLOUD, "EPSG:28992", "autzen.las"),
      "EPSG:28992", "Oregon GIC Lambert (ft)");
  const auto same =
      Upload(wkt, v1::SCENE_KIND_POINT_CLOUD, "EPSG:2994", "autzen.las");
  EXPECT_TRUE(same.ok()) << same.error_message();
  // Without a CRS record anything declared is taken at its word.
  EXPECT_TRUE(
      Upload(plain, v1::SCENE_KIND_POINT_CLOUD, "EPSG:28992", "autzen.las")
          .ok());
  // A real OGC WKT VLR (LAS 1.4).
  const std::string nm = ReadFile(SharedData("las-formats/1_4_w_evlr.las"));
  ExpectContradiction(
      Upload(nm, v1::SCENE_KIND_POINT_CLOUD, "EPSG:7415", "nm.las"),
      "EPSG:7415", "New Mexico Central");
  EXPECT_TRUE(
      Upload(nm, v1::SCENE_KIND_POINT_CLOUD, "EPSG:2903", "nm.las").ok());
  // AHN3 states no CRS.
  EXPECT_TRUE(
      Upload(ReadFile(SharedData("ahn3-delft/ahn3_crop_84880_447480_100m.las")),
             v1::SCENE_KIND_POINT_CLOUD, "EPSG:28992", "ahn3.las")
          .ok());
}

// Submit refuses a pair with no transformation between them, naming both.
TEST_F(DeclaredCrs, RepairRefusesScenesWithNoTransformationBetweenThem) {
  v1::Scene city, cloud;
  ASSERT_TRUE(
      client_
          ->Upload(ReadFile(SharedData("ahn3-delft/delft_lod1.city.json")),
                   v1::SCENE_KIND_CITY_MODEL, "EPSG:7415", "d.city.json", &city,
                   1 << 20)
          .ok());
  ASSERT_TRUE(client_
                  ->Upload(ReadFile(SharedData(
                               "ahn3-delft/ahn3_crop_84880_447480_100m.las")),
                           v1::SCENE_KIND_POINT_CLOUD, "LOCAL", "ahn3.las",
                           &cloud, 1 << 20)
                  .ok());
  v1::SubmitJobRequest req;
  req.set_type(v1::JOB_TYPE_REPAIR);
  req.add_scene_ids(city.id());
  req.add_scene_ids(cloud.id());
  v1::SubmitJobResponse resp;
  const auto st = client_->Submit(req, &resp);
  EXPECT_EQ(st.error_code(), grpc::StatusCode::FAILED_PRECONDITION);
  EXPECT_THAT(st.error_message(),
              AllOf(HasSubstr("LOCAL"), HasSubstr("EPSG:7415"),
                    HasSubstr("no transformation")));
  EXPECT_EQ(DetailsOf(st).reason, "SCENE_ROLE_MISMATCH");
}

}  // namespace
}  // namespace vantage::testing
