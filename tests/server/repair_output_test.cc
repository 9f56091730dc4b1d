#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include "core/geo/crs_transformer.h"
#include "server/convert.h"
#include "server/pipelines/repair_job.h"
#include "vantage/v1/job.pb.h"

namespace vantage::server {
namespace {

// A district-sized repair result: 10,000 ROIs with 12-vertex outlines over
// 2,000 clusters. The job the API shows stays far below a stock client's
// 4 MiB limit; the detail is in the artifacts.
TEST(RepairJobOutput, AJobWithTenThousandRoisStaysUnderOneMebibyte) {
  repair::RepairResult r;
  for (int i = 0; i < 10000; ++i) {
    detect::Roi roi;
    roi.building_id = "NL.IMBAG.Pand.0503100000" + std::to_string(100000 + i);
    roi.kind =
        i % 3 == 0 ? detect::ErrorKind::kNoData : detect::ErrorKind::kOutlier;
    roi.area_m2 = 3.5 + i % 7;
    geometry::Ring2 ring;
    for (int k = 0; k < 12; ++k)
      ring.emplace_back(84000.123 + i + k, 447000.456 + k * 0.5);
    roi.polygon.push_back(ring);
    r.detection.rois.push_back(roi);
  }
  for (int c = 0; c < 2000; ++c) {
    detect::RoiCluster cl;
    repair::ClusterRow row;
    row.cluster = c;
    for (int k = 0; k < 5; ++k) {
      cl.members.push_back(c * 5 + k);
      row.rois.push_back(c * 5 + k);
    }
    row.overlap = 0.75;
    row.visibility_rate = 0.9;
    r.clusters.push_back(cl);
    r.table.push_back(row);
  }
  for (const char* stage :
       {"detect", "cluster", "surface", "viewpoints", "route", "avoid"}) {
    r.stage_seconds.emplace_back(stage, 1.0);
  }
  const auto made = RepairJobOutput(r, repair::RepairParams(), "EPSG:7415");
  ASSERT_TRUE(made.ok()) << made.status();
  const JobOutput& out = *made;

  v1::Job job;
  job.set_id("job-0123456789abcdef");
  *job.mutable_result() = out.result;
  for (const auto& a : out.artifacts) {
    auto* info = job.add_artifacts();
    info->set_name(a.name);
    info->set_media_type(a.media_type);
    info->set_size_bytes(static_cast<int64_t>(a.data.size()));
  }
  EXPECT_LT(job.ByteSizeLong(), 1u << 20);
  EXPECT_LT(job.ByteSizeLong(), 4096u);  // a summary, whatever the size
  EXPECT_EQ(out.result.repair().roi_count(), 10000);
  EXPECT_EQ(out.result.repair().no_data_roi_count(), 3334);
  EXPECT_EQ(out.result.repair().cluster_count(), 2000);
  EXPECT_NEAR(out.result.repair().mean_visibility_rate(), 0.9, 1e-9);

  // Everything is in the artifacts.
  v1::RepairRois rois;
  v1::RepairClusters clusters;
  for (const auto& a : out.artifacts) {
    if (a.name == "rois.json") {
      ASSERT_TRUE(FromJson(a.data, &rois).ok());
    }
    if (a.name == "clusters.json") {
      ASSERT_TRUE(FromJson(a.data, &clusters).ok());
    }
  }
  ASSERT_EQ(rois.rois_size(), 10000);
  EXPECT_EQ(rois.rois(9999).polygon(0).x_size(), 12);
  EXPECT_EQ(rois.rois(9999).cluster(), 1999);
  EXPECT_EQ(clusters.clusters_size(), 2000);
}

// GetJob through the real conversion: a record as the store returns it,
// with worst-case labels and a long error, plus the artifact list.
TEST(JobToProto, AGetJobOfTheLargestRepairResultAndAListPageFitAStockClient) {
  repair::RepairResult r;
  r.fleet.missions.emplace_back();  // one drone's (empty) mission
  for (int i = 0; i < 10000; ++i) {
    detect::Roi roi;
    roi.building_id = "b" + std::to_string(i);
    roi.polygon.push_back({{0, 0}, {1, 0}, {1, 1}});
    r.detection.rois.push_back(roi);
  }
  const auto made = RepairJobOutput(r, repair::RepairParams(), "EPSG:7415");
  ASSERT_TRUE(made.ok()) << made.status();
  const JobOutput& out = *made;
  storage::JobRecord rec;
  rec.id = "job-1";
  rec.type = "repair";
  rec.state = storage::JobState::kFailed;
  rec.params_json = "{\"gsd_m\":0.01}";
  for (int i = 0; i < 32; ++i)
    rec.labels["key_" + std::to_string(i)] = std::string(120, 'v');
  rec.error = std::string(200000, 'e') + "\xc3\xa9";  // a 200 kB reader message
  rec.result_json = ToJson(out.result);
  std::vector<storage::ArtifactInfo> artifacts;
  for (const auto& a : out.artifacts)
    artifacts.push_back(
        {a.name, a.media_type, static_cast<int64_t>(a.data.size())});
  v1::Job job;
  ToProto(rec, artifacts, /*with_result=*/true, &job);
  EXPECT_EQ(job.result().repair().roi_count(), 10000);
  EXPECT_EQ(job.repair().gsd_m(), 0.01);
  EXPECT_EQ(job.artifacts_size(), 5);
  EXPECT_LT(job.ByteSizeLong(), 1u << 20);
  v1::Job summary;
  ToProto(rec, {}, /*with_result=*/false, &summary);
  EXPECT_FALSE(summary.has_result());
  EXPECT_LE(summary.error().size(), kMaxSummaryErrorBytes + 3);
  // The largest ListJobs page (250 such summaries) stays below 4 MiB.
  EXPECT_LT(250 * summary.ByteSizeLong(), 4u << 20);
}

TEST(TruncateUtf8, NeverSplitsACharacter) {
  EXPECT_EQ(TruncateUtf8("abc", 5), "abc");
  EXPECT_EQ(TruncateUtf8("ab\xc3\xa9", 3), "ab...");
  EXPECT_EQ(TruncateUtf8("abcdef", 3), "abc...");
}

}  // namespace
}  // namespace vantage::server

namespace vantage::server {
namespace {

std::vector<std::string> ArtifactNames(const JobOutput& out) {
  std::vector<std::string> names;
  for (const auto& a : out.artifacts) names.push_back(a.name);
  return names;
}

// RFC 7946 for GIS tools plus the scene-CRS outlines; a LOCAL scene has no
// WGS84, so only the latter.
TEST(RepairJobOutput, GeoJsonInWgs84AndInTheSceneCrs) {
  repair::RepairResult r;
  detect::Roi roi;
  roi.building_id = "b";
  roi.polygon.push_back({{85000, 447000}, {85001, 447000}, {85001, 447001}});
  r.detection.rois.push_back(roi);
  const auto geo = RepairJobOutput(r, repair::RepairParams(), "EPSG:7415");
  ASSERT_TRUE(geo.ok()) << geo.status();
  EXPECT_THAT(ArtifactNames(*geo),
              ::testing::IsSupersetOf({"rois.geojson", "rois.scene-crs.geojson",
                                       "rois.json", "clusters.json"}));
  for (const auto& a : geo->artifacts) {
    if (a.name == "rois.geojson") {
      EXPECT_EQ(a.media_type, "application/geo+json");
      EXPECT_THAT(a.data, ::testing::HasSubstr("[4.3"));  // Delft, lon 4.36
      EXPECT_THAT(a.data, ::testing::Not(::testing::HasSubstr("crs")));
    }
    if (a.name == "rois.scene-crs.geojson") {
      EXPECT_THAT(a.data, ::testing::HasSubstr("urn:ogc:def:crs:EPSG::7415"));
      EXPECT_THAT(a.data, ::testing::HasSubstr("[85000.0,447000.0]"));
    }
  }
  const auto local = RepairJobOutput(r, repair::RepairParams(), "LOCAL");
  ASSERT_TRUE(local.ok()) << local.status();
  EXPECT_THAT(
      ArtifactNames(*local),
      ::testing::AllOf(::testing::Contains("rois.scene-crs.geojson"),
                       ::testing::Not(::testing::Contains("rois.geojson"))));
}

}  // namespace
}  // namespace vantage::server

namespace vantage::server {
namespace {

// A cloud in ETRS89 / UTM 31N brought into RD New + NAP: the RD points it
// was made from come back (PROJ both ways: a round-trip check, the
// absolute accuracy is CrsTransformer's test); heights untouched.
TEST(CloudInCityCrs, TransformsAnotherHorizontalCrsAndKeepsHeights) {
  geometry::PointCloud rd;
  for (int i = 0; i < 100; ++i)
    rd.Add({84880.0 + i, 447480.0 + 0.5 * i, 1.25 * i}, 6);
  auto to_utm = geo::CrsTransformer::Horizontal("EPSG:28992", "EPSG:25831");
  ASSERT_TRUE(to_utm.ok());
  geometry::PointCloud utm = rd;
  for (auto& p : utm.points) p = *(*to_utm)->Transform(p);
  ASSERT_GT((utm.points[0] - rd.points[0]).norm(), 1e4);  // really moved
  NullProgressSink sink;
  auto back =
      CloudInCityCrs(utm, "EPSG:25831", "EPSG:7415", NeverCancelled(), sink);
  ASSERT_TRUE(back.ok()) << back.status();
  ASSERT_EQ(back->size(), rd.size());
  for (size_t i = 0; i < rd.size(); ++i) {
    EXPECT_NEAR((back->points[i] - rd.points[i]).head<2>().norm(), 0, 1e-3);
    EXPECT_EQ(back->points[i].z(), rd.points[i].z());
    EXPECT_EQ(back->classification[i], 6);
  }
}

TEST(CloudInCityCrs, LeavesAgreeingCrsAloneAndRefusesTheImpossible) {
  geometry::PointCloud c;
  c.Add({84880.123456, 447480.654321, 3}, 2);
  NullProgressSink sink;
  auto same =
      CloudInCityCrs(c, "EPSG:28992", "EPSG:7415", NeverCancelled(), sink);
  ASSERT_TRUE(same.ok());
  EXPECT_EQ(same->points[0], c.points[0]);  // bit for bit
  auto none = CloudInCityCrs(c, "LOCAL", "EPSG:7415", NeverCancelled(), sink);
  EXPECT_EQ(none.status().code(), absl::StatusCode::kFailedPrecondition);
  CancelToken cancelled;
  cancelled.Cancel();
  auto stop = CloudInCityCrs(c, "EPSG:25831", "EPSG:7415", cancelled, sink);
  EXPECT_EQ(stop.status().code(), absl::StatusCode::kCancelled);
}

}  // namespace
}  // namespace vantage::server
