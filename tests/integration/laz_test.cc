// LAZ uploads against a real vantaged: stats equal to the LAS twin's,
// truncated and bit-flipped files refused with INVALID_ARGUMENT while the
// server stays up, and a repair job on a LAZ point cloud.

#include <gmock/gmock.h>
#include <google/protobuf/util/message_differencer.h>
#include <gtest/gtest.h>

#include <algorithm>
#include <chrono>
#include <cstring>
#include <random>

#include "tests/integration/client.h"
#include "tests/integration/daemon_test.h"
#include "tests/support/laz_encoder.h"
#include "tests/support/temp_dir.h"

namespace vantage::testing {
namespace {

using ::testing::HasSubstr;

class LazTest : public DaemonTest {
 protected:
  void ExpectServing() {
    v1::ServerInfo info;
    const grpc::Status st = client_->ServerInfo(&info);
    EXPECT_TRUE(st.ok()) << st.error_message();
    EXPECT_EQ(info.api_version(), "vantage.v1");
    EXPECT_TRUE(daemon_->Healthy());
  }
};

TEST_F(LazTest, LazUploadHasTheStatsOfItsLasTwin) {
  StartDaemon({"--workers", "0"});
  v1::Scene laz, las;
  auto st = client_->Upload(ReadFile(SharedData("las-formats/simple.laz")),
                            v1::SCENE_KIND_POINT_CLOUD, "EPSG:2994",
                            "simple.laz", &laz);
  ASSERT_TRUE(st.ok()) << st.error_message();
  st = client_->Upload(ReadFile(SharedData("las-formats/simple.las")),
                       v1::SCENE_KIND_POINT_CLOUD, "EPSG:2994", "simple.las",
                       &las);
  ASSERT_TRUE(st.ok()) << st.error_message();
  EXPECT_EQ(laz.format(), "laz");
  EXPECT_EQ(las.format(), "las");
  EXPECT_EQ(laz.stats().element_count(), 1065);
  EXPECT_TRUE(google::protobuf::util::MessageDifferencer::Equals(laz.stats(),
                                                                 las.stats()))
      << laz.stats().DebugString() << "\n"
      << las.stats().DebugString();

  // The layered (LAS 1.4, point format 6) twin too, declared with the CRS
  // its WKT VLR names (NAD83(HARN) / New Mexico Central (ftUS)); simple.las
  // carries none.
  v1::Scene laz14, las14;
  ASSERT_TRUE(client_
                  ->Upload(ReadFile(SharedData("las-formats/1_4_w_evlr.laz")),
                           v1::SCENE_KIND_POINT_CLOUD, "EPSG:2903", "a.laz",
                           &laz14)
                  .ok());
  ASSERT_TRUE(client_
                  ->Upload(ReadFile(SharedData("las-formats/1_4_w_evlr.las")),
                           v1::SCENE_KIND_POINT_CLOUD, "EPSG:2903", "a.las",
                           &las14)
                  .ok());
  EXPECT_EQ(laz14.stats().element_count(), 1000);
  EXPECT_TRUE(google::protobuf::util::MessageDifferencer::Equals(laz14.stats(),
                                                                 las14.stats()))
      << laz14.stats().DebugString() << "\n"
      << las14.stats().DebugString();

  // The repair job's point-cloud role lists LAZ wherever it lists LAS.
  grpc::ClientContext ctx;
  v1::DescribeJobTypesResponse types;
  ASSERT_TRUE(client_->jobs()
                  .DescribeJobTypes(&ctx, v1::DescribeJobTypesRequest(), &types)
                  .ok());
  bool saw_las = false;
  for (const auto& t : types.job_types()) {
    for (const auto& role : t.scene_roles()) {
      const auto& f = role.formats();
      if (std::find(f.begin(), f.end(), "las") == f.end()) continue;
      saw_las = true;
      EXPECT_NE(std::find(f.begin(), f.end(), "laz"), f.end())
          << t.name() << " role " << role.name();
    }
  }
  EXPECT_TRUE(saw_las);
}

TEST_F(LazTest, TruncatedAndBitFlippedLazUploadsAreRefusedAndTheServerStaysUp) {
  StartDaemon({"--workers", "0"});
  const std::string good = ReadFile(SharedData("las-formats/simple.laz"));
  v1::Scene bad;
  // Cut in the middle of the (only) chunk.
  auto st =
      client_->Upload(good.substr(0, good.size() / 2),
                      v1::SCENE_KIND_POINT_CLOUD, "EPSG:2994", "cut.laz", &bad);
  EXPECT_EQ(st.error_code(), grpc::StatusCode::INVALID_ARGUMENT)
      << st.error_message();
  EXPECT_THAT(st.error_message(), HasSubstr("chunk table"));
  ExpectServing();
  // An 11-byte file.
  st = client_->Upload(good.substr(0, 11), v1::SCENE_KIND_POINT_CLOUD,
                       "EPSG:2994", "tiny.laz", &bad);
  EXPECT_EQ(st.error_code(), grpc::StatusCode::INVALID_ARGUMENT);
  ExpectServing();
  // Bit flips in the compressed points only (after the chunk's raw first
  // record, before the chunk table): no header field gives them away.
  uint32_t offset;
  std::memcpy(&offset, good.data() + 96, 4);
  int64_t table;
  std::memcpy(&table, good.data() + offset, 8);
  std::mt19937 rng(42);
  for (int trial = 0; trial < 3; ++trial) {
    std::string flipped = good;
    for (int f = 0; f < 16; ++f) {
      const size_t at = offset + 8 + 34 + rng() % (table - offset - 8 - 34);
      flipped[at] = static_cast<char>(flipped[at] ^ (1 << (rng() % 8)));
    }
    const auto start = std::chrono::steady_clock::now();
    st = client_->Upload(flipped, v1::SCENE_KIND_POINT_CLOUD, "EPSG:2994",
                         "flipped.laz", &bad);
    EXPECT_EQ(st.error_code(), grpc::StatusCode::INVALID_ARGUMENT)
        << "trial " << trial << ": " << st.error_message();
    EXPECT_THAT(st.error_message(), HasSubstr("LAZ chunk 0"));
    EXPECT_LT(std::chrono::steady_clock::now() - start,
              std::chrono::seconds(10));
    ExpectServing();
  }
  // And the good file still uploads.
  v1::Scene ok;
  st = client_->Upload(good, v1::SCENE_KIND_POINT_CLOUD, "EPSG:2994",
                       "simple.laz", &ok);
  EXPECT_TRUE(st.ok()) << st.error_message();
}

// The Delft sample's AHN3 crop, LAZ-compressed by the test encoder (the
// municipality's archive ships LAZ), with the 3D BAG LoD1 model.
TEST_F(LazTest, RepairJobRunsOnALazPointCloud) {
  StartDaemon();
  auto laz = EncodeLaz(
      ReadFile(SharedData("ahn3-delft/ahn3_crop_84880_447480_100m.las")));
  ASSERT_TRUE(laz.ok()) << laz.status();
  v1::Scene city, cloud;
  ASSERT_TRUE(
      client_
          ->Upload(ReadFile(SharedData("ahn3-delft/delft_lod1.city.json")),
                   v1::SCENE_KIND_CITY_MODEL, "EPSG:7415", "delft.city.json",
                   &city)
          .ok());
  auto st = client_->Upload(*laz, v1::SCENE_KIND_POINT_CLOUD, "EPSG:7415",
                            "ahn3.laz", &cloud, 1 << 20);
  ASSERT_TRUE(st.ok()) << st.error_message();
  EXPECT_EQ(cloud.format(), "laz");
  EXPECT_EQ(cloud.stats().element_count(), 99005);
  EXPECT_EQ(cloud.stats().counts().at("class_6"), 33932);
  v1::SubmitJobRequest req;
  req.set_type(v1::JOB_TYPE_REPAIR);
  req.add_scene_ids(city.id());
  req.add_scene_ids(cloud.id());
  req.mutable_repair()->set_poisson_depth(7);
  req.mutable_repair()->set_seed(3);
  v1::SubmitJobResponse resp;
  st = client_->Submit(req, &resp);
  ASSERT_TRUE(st.ok()) << st.error_message();
  std::vector<v1::JobEvent> events;
  ASSERT_TRUE(client_
                  ->Watch(resp.job().id(), 0, &events, SIZE_MAX,
                          std::chrono::seconds(1200))
                  .ok());
  ASSERT_FALSE(events.empty());
  ASSERT_EQ(events.back().state().state(), v1::JOB_STATE_SUCCEEDED)
      << events.back().state().message();
  v1::Job job;
  ASSERT_TRUE(client_->GetJob(resp.job().id(), &job).ok());
  EXPECT_GT(job.result().repair().roi_count(), 0);
}

}  // namespace
}  // namespace vantage::testing
