// SCENE_KIND_CAMERAS end to end (issue 9 stage 7): the camera poses of a
// prior flight uploaded through a real vantaged (gRPC and the CLI), their
// metadata read back, and hostile uploads refused with the line.

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <fstream>
#include <nlohmann/json.hpp>

#include "tests/integration/cli_runner.h"
#include "tests/integration/client.h"
#include "tests/integration/daemon.h"
#include "tests/integration/daemon_test.h"
#include "tests/support/temp_dir.h"

namespace vantage::testing {
namespace {

using ::testing::HasSubstr;

// A Metashape-style export: comment, commented header, tab-separated rows.
const char kMetashape[] =
    "# Cameras (3)\n"
    "# PhotoID, X, Y, Z, Omega, Phi, Kappa\n"
    "DJI_0001.JPG\t84900.5\t447500.25\t60.0\t0.0\t0.0\t0.0\n"
    "DJI_0002.JPG\t84920.0\t447500.00\t61.5\t1.2\t-0.8\t90.0\n"
    "DJI_0003.JPG\t84940.0\t447530.00\t59.0\t30.0\t0.0\t180.0\n";

class CamerasTest : public DaemonTest {
 protected:
  v1::Scene Get(const std::string& id) {
    v1::Scene s;
    grpc::ClientContext ctx;
    v1::GetSceneRequest req;
    req.set_scene_id(id);
    const grpc::Status st = client_->scenes().GetScene(&ctx, req, &s);
    EXPECT_TRUE(st.ok()) << st.error_message();
    return s;
  }
};

TEST_F(CamerasTest, UploadsCameraPosesAndReadsTheirMetadataBack) {
  StartDaemon();
  v1::Scene up;
  const grpc::Status st = client_->Upload(kMetashape, v1::SCENE_KIND_CAMERAS,
                                          "EPSG:28992", "prior.txt", &up);
  ASSERT_TRUE(st.ok()) << st.error_message();
  const v1::Scene s = Get(up.id());
  EXPECT_EQ(s.kind(), v1::SCENE_KIND_CAMERAS);
  EXPECT_EQ(s.format(), "txt");
  EXPECT_EQ(s.crs(), "EPSG:28992");
  EXPECT_EQ(s.stats().element_count(), 3);
  EXPECT_EQ(s.stats().counts().at("cameras"), 3);
  EXPECT_EQ(s.stats().counts().at("with_intrinsics"), 0);
  EXPECT_DOUBLE_EQ(s.stats().bbox().min().x(), 84900.5);
  EXPECT_DOUBLE_EQ(s.stats().bbox().max().y(), 447530);
  EXPECT_DOUBLE_EQ(s.stats().bbox().max().z(), 61.5);

  // The CLI: --kind cameras, format from the name.
  const std::string path = dir_.File("prior.csv");
  {
    std::ofstream(path) << "id,x,y,z,yaw,pitch,roll\n"
                           "a,1,2,3,0,-90,0\nb,4,5,6,90,-45,0\n";
  }
  const CliRun cli =
      Cli(daemon_->address(),
          "--json scene upload --kind cameras --crs LOCAL " + path);
  ASSERT_EQ(cli.code, 0) << cli.all();
  const auto json = nlohmann::json::parse(cli.out);
  EXPECT_EQ(json["kind"], "SCENE_KIND_CAMERAS");
  EXPECT_EQ(json["format"], "csv");
  EXPECT_EQ(json["stats"]["element_count"], "2") << cli.out;
  const CliRun list = Cli(daemon_->address(), "scene list");
  ASSERT_EQ(list.code, 0) << list.all();
  EXPECT_THAT(list.out, HasSubstr("cameras"));
}

TEST_F(CamerasTest, HostileCameraUploadsAreRefusedWithTheLine) {
  StartDaemon();
  v1::Scene s;
  grpc::Status st = client_->Upload(
      "id,x,y,z,omega,phi,kappa\na,1,2,3,0,0,0\nb,1,2,nan,0,0,0\n",
      v1::SCENE_KIND_CAMERAS, "EPSG:28992", "bad.csv", &s);
  EXPECT_EQ(st.error_code(), grpc::StatusCode::INVALID_ARGUMENT);
  EXPECT_THAT(st.error_message(), HasSubstr("line 3, column 4"));
  st = client_->Upload(std::string("\x00\x01\x02\xff\n\xfe", 6),
                       v1::SCENE_KIND_CAMERAS, "EPSG:28992", "g.csv", &s);
  EXPECT_EQ(st.error_code(), grpc::StatusCode::INVALID_ARGUMENT);
  st = client_->Upload("id,x,y,z,omega,phi,kappa\n", v1::SCENE_KIND_CAMERAS,
                       "EPSG:28992", "empty.csv", &s);
  EXPECT_EQ(st.error_code(), grpc::StatusCode::INVALID_ARGUMENT);
  EXPECT_THAT(st.error_message(), HasSubstr("no camera poses"));
  // An explicit format of another kind is refused (the file name alone
  // does not decide for this kind: a known kind's header is sniffed).
  st = client_->Upload(kMetashape, v1::SCENE_KIND_CAMERAS, "EPSG:28992",
                       "x.csv", &s, 64 * 1024, "las");
  EXPECT_EQ(st.error_code(), grpc::StatusCode::INVALID_ARGUMENT);
  EXPECT_THAT(st.error_message(), HasSubstr("not a cameras format"));
  // An over-long line in a large upload is refused as well.
  std::string big = "id,x,y,z,yaw,pitch,roll\n";
  for (int i = 0; i < 20000; ++i)
    big += "c" + std::to_string(i) + ",1,2,3,0,-90,0\n";
  big += std::string(100000, '7') + "\n";
  st =
      client_->Upload(big, v1::SCENE_KIND_CAMERAS, "EPSG:28992", "big.csv", &s);
  EXPECT_EQ(st.error_code(), grpc::StatusCode::INVALID_ARGUMENT);
  EXPECT_THAT(st.error_message(), HasSubstr("line 20002"));
  // The server is still healthy and stored nothing.
  grpc::ClientContext ctx;
  v1::ListScenesResponse resp;
  ASSERT_TRUE(
      client_->scenes().ListScenes(&ctx, v1::ListScenesRequest(), &resp).ok());
  EXPECT_EQ(resp.scenes_size(), 0);
}

}  // namespace
}  // namespace vantage::testing
