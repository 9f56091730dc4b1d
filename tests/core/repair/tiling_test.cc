#include "core/repair/tiling.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <random>

#include "tests/support/status_matchers.h"

namespace vantage::repair {
namespace {

using ::testing::HasSubstr;
using ::vantage::testing::IsOk;
using ::vantage::testing::StatusIs;

detect::RoiCluster Cluster(double x0, double y0, double x1, double y1) {
  detect::RoiCluster c;
  c.min = {x0, y0};
  c.max = {x1, y1};
  return c;
}

TEST(TileOf, GridIsAlignedToTheCrsOriginAndHalfOpen) {
  EXPECT_EQ(*TileOf({0, 0}, 100), (TileKey{0, 0}));
  EXPECT_EQ(*TileOf({99.999, 0}, 100), (TileKey{0, 0}));
  EXPECT_EQ(*TileOf({100, 0}, 100), (TileKey{1, 0}));
  EXPECT_EQ(*TileOf({-0.001, -100}, 100), (TileKey{-1, -1}));
  EXPECT_EQ(*TileOf({85'000.5, 447'250}, 500), (TileKey{170, 894}));
  EXPECT_THAT(TileOf({0, 0}, 0), StatusIs(absl::StatusCode::kInvalidArgument,
                                          HasSubstr("positive")));
  EXPECT_THAT(TileOf({NAN, 0}, 10), StatusIs(absl::StatusCode::kInvalidArgument,
                                             HasSubstr("finite")));
  EXPECT_THAT(TileOf({1e300, 0}, 10),
              StatusIs(absl::StatusCode::kInvalidArgument, HasSubstr("far")));
}

// A cluster straddling a tile border (its ROIs on both sides) belongs to
// exactly one tile, the one holding the centre of its box, and that tile's
// crop covers the whole box plus the margin.
TEST(AssignClustersToTiles, AClusterOnABorderIsOwnedOnceByItsCentresTile) {
  const std::vector<detect::RoiCluster> clusters = {
      Cluster(90, 10, 130, 30),    // centre 110: tile (1, 0), crosses x = 100
      Cluster(10, 10, 20, 20),     // tile (0, 0)
      Cluster(60, 120, 80, 140),   // tile (0, 1)
      Cluster(150, 40, 190, 60),   // tile (1, 0)
      Cluster(-30, -20, -10, -5),  // tile (-1, -1)
  };
  const auto tiles = AssignClustersToTiles(clusters, 100, 25);
  ASSERT_THAT(tiles, IsOk());
  ASSERT_EQ(tiles->size(), 4u);
  // Ordered south to north, west to east.
  EXPECT_EQ((*tiles)[0].key, (TileKey{-1, -1}));
  EXPECT_EQ((*tiles)[1].key, (TileKey{0, 0}));
  EXPECT_EQ((*tiles)[2].key, (TileKey{1, 0}));
  EXPECT_EQ((*tiles)[3].key, (TileKey{0, 1}));
  EXPECT_EQ((*tiles)[0].clusters, (std::vector<int>{4}));
  EXPECT_EQ((*tiles)[1].clusters, (std::vector<int>{1}));
  EXPECT_EQ((*tiles)[2].clusters, (std::vector<int>{0, 3}));
  EXPECT_EQ((*tiles)[3].clusters, (std::vector<int>{2}));
  // Tile (1, 0): the union of its two boxes, grown by 25 m: it reaches back
  // over the border into tile (0, 0) as far as its cluster does.
  EXPECT_EQ((*tiles)[2].crop_min, Eigen::Vector2d(65, -15));
  EXPECT_EQ((*tiles)[2].crop_max, Eigen::Vector2d(215, 85));
  EXPECT_THAT(
      AssignClustersToTiles(clusters, 100, -1),
      StatusIs(absl::StatusCode::kInvalidArgument, HasSubstr("margin")));
  EXPECT_THAT(
      AssignClustersToTiles({Cluster(0, NAN, 1, 1)}, 100, 0),
      StatusIs(absl::StatusCode::kInvalidArgument, HasSubstr("cluster 0")));
}

// Random districts: every cluster in exactly one tile, the tile that holds
// its reference point, its box inside the tile's crop.
TEST(AssignClustersToTiles, EveryClusterInExactlyOneTile) {
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> pos(-1000, 3000), side(1, 80);
  for (int round = 0; round < 20; ++round) {
    std::vector<detect::RoiCluster> clusters;
    for (int i = 0; i < 300; ++i) {
      const double x = pos(rng), y = pos(rng);
      clusters.push_back(Cluster(x, y, x + side(rng), y + side(rng)));
    }
    const double size = 150 + 100 * round;
    const auto tiles = AssignClustersToTiles(clusters, size, 40);
    ASSERT_THAT(tiles, IsOk());
    std::vector<int> seen(clusters.size(), 0);
    for (const TileWork& t : *tiles) {
      EXPECT_FALSE(t.clusters.empty());
      EXPECT_TRUE(std::is_sorted(t.clusters.begin(), t.clusters.end()));
      for (const int c : t.clusters) {
        ++seen[static_cast<size_t>(c)];
        const auto& cl = clusters[static_cast<size_t>(c)];
        EXPECT_EQ(*TileOf(ClusterReferencePoint(cl), size), t.key);
        EXPECT_TRUE((cl.min.array() - 40 >= t.crop_min.array() - 1e-9).all());
        EXPECT_TRUE((cl.max.array() + 40 <= t.crop_max.array() + 1e-9).all());
      }
    }
    for (const int s : seen) EXPECT_EQ(s, 1);
  }
}

TEST(CropCloud, KeepsPointsInTheClosedBoxWithTheirClassesInOrder) {
  geometry::PointCloud c;
  c.Add({0, 0, 1}, 2);
  c.Add({10, 10, 2}, 6);
  c.Add({10.0001, 5, 3}, 6);
  c.Add({5, 5, 4}, 1);
  c.Add({5, -1, 5}, 6);
  const geometry::PointCloud out = CropCloud(c, {0, 0}, {10, 10});
  ASSERT_EQ(out.size(), 3u);
  EXPECT_EQ(out.points[0].z(), 1);
  EXPECT_EQ(out.points[1].z(), 2);
  EXPECT_EQ(out.points[2].z(), 4);
  EXPECT_EQ(out.classification, (std::vector<uint8_t>{2, 6, 1}));
}

ClusterRow Row(int cluster) {
  ClusterRow r;
  r.cluster = cluster;
  r.rois = {cluster * 2, cluster * 2 + 1};
  r.relative_height_m = 40 + cluster;
  r.flying_height_m = 50.5;
  r.top_m = 10.25;
  r.overlap = 0.75;
  r.gsd_m = 0.012;
  r.gsd_met = cluster % 2 == 0;
  r.viewpoints = 2;
  r.unsafe_viewpoints_removed = 1;
  r.kept_for_inclined_roofs = 1;
  r.eligible_points = 100;
  r.seen_points = 97;
  r.visibility_rate = 0.97;
  r.steps.push_back(
      {0.7, 2, 90, 100, 0.9, viewpoints::DensifyVerdict::kAccepted});
  r.steps.push_back(
      {0.75, 3, 97, 100, 0.97, viewpoints::DensifyVerdict::kSmallGain});
  return r;
}

viewpoints::Viewpoint Vp(int cluster, double x) {
  viewpoints::Viewpoint v;
  v.position = {x, 2 * x, 60.125};
  v.cluster = cluster;
  v.kept_for_inclined_roof = x > 5;
  v.heading_rad = 0.25;
  return v;
}

TileViewpoints Tile(int index, std::vector<int> clusters) {
  TileViewpoints t;
  t.tile = index;
  t.clusters = clusters;
  for (const int c : clusters) {
    t.plan.table.push_back(Row(c));
    t.plan.viewpoints.push_back(Vp(c, c * 10.0 + 1));
    t.plan.viewpoints.push_back(Vp(c, c * 10.0 + 2));
  }
  t.plan.unsafe_viewpoints_removed = static_cast<int>(clusters.size());
  t.seconds = 1.5;
  t.setup_seconds = 0.5;
  t.cropped_points = 12345;
  t.worker = "host:1:abc/w0";
  return t;
}

TEST(TileViewpointsJson, RoundTripsEveryField) {
  const TileViewpoints t = Tile(3, {1, 4});
  const auto back = TileViewpointsFromJson(TileViewpointsToJson(t));
  ASSERT_THAT(back, IsOk());
  EXPECT_EQ(back->tile, 3);
  EXPECT_EQ(back->clusters, t.clusters);
  EXPECT_EQ(back->seconds, 1.5);
  EXPECT_EQ(back->setup_seconds, 0.5);
  EXPECT_EQ(back->cropped_points, 12345);
  EXPECT_EQ(back->worker, t.worker);
  EXPECT_EQ(back->plan.unsafe_viewpoints_removed, 2);
  ASSERT_EQ(back->plan.table.size(), 2u);
  const ClusterRow& r = back->plan.table[1];
  const ClusterRow e = Row(4);
  EXPECT_EQ(r.cluster, 4);
  EXPECT_EQ(r.rois, e.rois);
  EXPECT_EQ(r.relative_height_m, e.relative_height_m);
  EXPECT_EQ(r.flying_height_m, e.flying_height_m);
  EXPECT_EQ(r.top_m, e.top_m);
  EXPECT_EQ(r.overlap, e.overlap);
  EXPECT_EQ(r.gsd_m, e.gsd_m);
  EXPECT_EQ(r.gsd_met, e.gsd_met);
  EXPECT_EQ(r.viewpoints, e.viewpoints);
  EXPECT_EQ(r.unsafe_viewpoints_removed, 1);
  EXPECT_EQ(r.kept_for_inclined_roofs, 1);
  EXPECT_EQ(r.eligible_points, 100);
  EXPECT_EQ(r.seen_points, 97);
  EXPECT_EQ(r.visibility_rate, 0.97);
  ASSERT_EQ(r.steps.size(), 2u);
  EXPECT_EQ(r.steps[1].verdict, viewpoints::DensifyVerdict::kSmallGain);
  EXPECT_EQ(r.steps[1].overlap, 0.75);
  ASSERT_EQ(back->plan.viewpoints.size(), 4u);
  const auto& v = back->plan.viewpoints[3];
  EXPECT_EQ(v.position, Eigen::Vector3d(42, 84, 60.125));
  EXPECT_EQ(v.cluster, 4);
  EXPECT_TRUE(v.kept_for_inclined_roof);
  EXPECT_EQ(v.heading_rad, 0.25);
}

// Malformed artifacts: truncated at every length, single bit flips, huge
// counts and wrong types are refused (never a crash, never a silent zero).
TEST(TileViewpointsJson, RefusesMalformedDocuments) {
  const std::string good = TileViewpointsToJson(Tile(0, {0, 1}));
  for (size_t n = 0; n < good.size(); ++n) {
    EXPECT_FALSE(TileViewpointsFromJson(good.substr(0, n)).ok()) << n;
  }
  std::mt19937 rng(3);
  for (int i = 0; i < 2000; ++i) {
    std::string bad = good;
    const size_t at = rng() % bad.size();
    bad[at] = static_cast<char>(bad[at] ^ (1 << (rng() % 8)));
    (void)TileViewpointsFromJson(bad);  // must not crash
  }
  const auto refuse = [](const std::string& doc, const char* what) {
    EXPECT_THAT(TileViewpointsFromJson(doc),
                StatusIs(absl::StatusCode::kInvalidArgument, HasSubstr(what)))
        << doc;
  };
  const auto with = [&](const std::string& from, const std::string& to) {
    std::string s = good;
    const size_t at = s.find(from);
    EXPECT_NE(at, std::string::npos) << from;
    return s.replace(at, from.size(), to);
  };
  refuse("[]", "not an object");
  refuse(with("\"tile\":0", "\"tile\":\"0\""), "tile.tile");
  refuse(with("\"tile\":0", "\"tile\":99999999999"), "32-bit");
  refuse(with("\"tile\":0", "\"tilf\":0"), "missing member 'tile'");
  refuse(with("\"clusters\":[0,1]", "\"clusters\":[0,-1]"), "indices");
  refuse(with("\"seconds\":1.5", "\"seconds\":true"), "seconds");
  refuse(with("\"verdict\":0", "\"verdict\":7"), "verdict");
  refuse(with("\"gsd_met\":true", "\"gsd_met\":1"), "gsd_met");
  refuse(with("[1.0,2.0,60.125]", "[1.0,2.0]"), "position");
  refuse(with("\"worker\":\"host:1:abc/w0\"", "\"worker\":5"), "worker");
  // A count field the size of the document's memory: the array is refused
  // by its length before anything is built from it.
  std::string huge = "{\"tile\":0,\"clusters\":[";
  for (int i = 0; i < 1'000'001; ++i) huge += i ? ",0" : "0";
  huge += "]}";
  refuse(huge, "10^6");
}

TEST(MergeTileViewpoints, UnionInClusterOrderWhateverTheTileOrder) {
  const std::vector<TileViewpoints> tiles = {Tile(2, {3}), Tile(0, {0, 2}),
                                             Tile(1, {1})};
  const auto merged = MergeTileViewpoints(4, tiles);
  ASSERT_THAT(merged, IsOk());
  ASSERT_EQ(merged->table.size(), 4u);
  for (int c = 0; c < 4; ++c)
    EXPECT_EQ(merged->table[static_cast<size_t>(c)].cluster, c);
  ASSERT_EQ(merged->viewpoints.size(), 8u);
  for (size_t i = 0; i < 8; ++i) {
    EXPECT_EQ(merged->viewpoints[i].cluster, static_cast<int>(i / 2));
    EXPECT_EQ(merged->viewpoints[i].position.x(),
              static_cast<double>(i / 2) * 10 + 1 + static_cast<double>(i % 2));
  }
  EXPECT_EQ(merged->unsafe_viewpoints_removed, 4);
  // Deterministic: any permutation of the tiles gives the same merge.
  const auto again = MergeTileViewpoints(4, {tiles[1], tiles[2], tiles[0]});
  ASSERT_THAT(again, IsOk());
  for (size_t i = 0; i < 8; ++i)
    EXPECT_EQ(again->viewpoints[i].position, merged->viewpoints[i].position);
}

TEST(MergeTileViewpoints, RefusesDuplicatesGapsAndForeignViewpoints) {
  EXPECT_THAT(MergeTileViewpoints(2, {Tile(0, {0, 1}), Tile(1, {1})}),
              StatusIs(absl::StatusCode::kInvalidArgument,
                       HasSubstr("cluster 1 is in tiles 0 and 1")));
  EXPECT_THAT(MergeTileViewpoints(3, {Tile(0, {0, 1})}),
              StatusIs(absl::StatusCode::kInvalidArgument,
                       HasSubstr("cluster 2 is in no tile")));
  EXPECT_THAT(MergeTileViewpoints(1, {Tile(0, {0, 1})}),
              StatusIs(absl::StatusCode::kInvalidArgument,
                       HasSubstr("names cluster 1 of 1")));
  TileViewpoints foreign = Tile(0, {0});
  foreign.plan.viewpoints.push_back(Vp(1, 3));
  EXPECT_THAT(
      MergeTileViewpoints(2, {foreign, Tile(1, {1})}),
      StatusIs(absl::StatusCode::kInvalidArgument, HasSubstr("does not own")));
  TileViewpoints short_rows = Tile(0, {0, 1});
  short_rows.plan.table.pop_back();
  EXPECT_THAT(MergeTileViewpoints(2, {short_rows}),
              StatusIs(absl::StatusCode::kInvalidArgument,
                       HasSubstr("1 rows for 2 clusters")));
  TileViewpoints swapped = Tile(0, {0, 1});
  std::swap(swapped.plan.table[0], swapped.plan.table[1]);
  EXPECT_THAT(MergeTileViewpoints(2, {swapped}),
              StatusIs(absl::StatusCode::kInvalidArgument,
                       HasSubstr("row 0 is cluster 1")));
}

}  // namespace
}  // namespace vantage::repair
