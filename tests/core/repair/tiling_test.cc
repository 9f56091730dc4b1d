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

// Every truncation of `good` is refused by `parse`, and 2,000 single bit
// flips (seeded) never crash it.
template <class Parse>
void ExpectTruncationsRefusedAndBitFlipsSafe(const std::string& good,
                                             Parse parse, unsigned seed) {
  for (size_t n = 0; n < good.size(); ++n) {
    EXPECT_FALSE(parse(good.substr(0, n)).ok()) << n;
  }
  std::mt19937 rng(seed);
  for (int i = 0; i < 2000; ++i) {
    std::string bad = good;
    const size_t at = rng() % bad.size();
    bad[at] = static_cast<char>(bad[at] ^ (1 << (rng() % 8)));
    (void)parse(bad);  // must not crash
  }
}

// `doc` with the first `from` replaced by `to` (which must be there).
std::string Replaced(std::string doc, const std::string& from,
                     const std::string& to) {
  const size_t at = doc.find(from);
  EXPECT_NE(at, std::string::npos) << from;
  if (at == std::string::npos) return doc;
  return doc.replace(at, from.size(), to);
}

// Malformed artifacts: truncated at every length, single bit flips, huge
// counts and wrong types are refused (never a crash, never a silent zero).
TEST(TileViewpointsJson, RefusesMalformedDocuments) {
  const std::string good = TileViewpointsToJson(Tile(0, {0, 1}));
  ExpectTruncationsRefusedAndBitFlipsSafe(good, TileViewpointsFromJson, 3);
  const auto refuse = [](const std::string& doc, const char* what) {
    EXPECT_THAT(TileViewpointsFromJson(doc),
                StatusIs(absl::StatusCode::kInvalidArgument, HasSubstr(what)))
        << doc;
  };
  const auto with = [&](const std::string& from, const std::string& to) {
    return Replaced(good, from, to);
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

// Paper defaults: H_max = 0.02 m * 8.8 mm / 2.41 um = 73.0 m, footprint
// 109.4 x 72.9 m, baseline at 70 % overlap 32.8 m, + 5 m safety + 2 cells.
TEST(RequiredTileMarginM, IsABaselineASafetyDistanceAndTwoCells) {
  RepairParams p;
  const double h = 0.02 * 8.8e-3 / 2.41e-6;
  const double baseline = 0.3 * h * 5472 * 2.41e-6 / 8.8e-3;
  EXPECT_NEAR(RequiredTileMarginM(p), baseline + 5 + 2, 1e-9);
  EXPECT_NEAR(RequiredTileMarginM(p), 39.8, 0.1);
  EXPECT_LT(RequiredTileMarginM(p), p.tiling.tile_margin_m);
  // A coarser GSD flies higher: the baseline and the margin grow with it.
  p.network.gsd_m = 0.05;
  EXPECT_NEAR(RequiredTileMarginM(p), 2.5 * baseline + 5 + 2, 1e-9);
  p.surface.dilated_cell_m = 3;
  EXPECT_NEAR(RequiredTileMarginM(p), 2.5 * baseline + 5 + 6, 1e-9);
  // Below the minimum relative height the minimum sets the footprint.
  p = RepairParams();
  p.network.gsd_m = 0.001;
  p.network.min_relative_height_m = 20;
  EXPECT_NEAR(RequiredTileMarginM(p),
              0.3 * 20 * 5472 * 2.41e-6 / 8.8e-3 + 5 + 2, 1e-9);
}

// A parent's detection and clustering: 5 ROIs in 3 clusters.
struct Parent {
  detect::DetectionResult detection;
  std::vector<detect::RoiCluster> clusters;
};

Parent MakeParent() {
  Parent p;
  for (int i = 0; i < 5; ++i) {
    detect::Roi r;
    r.building_id = "b" + std::to_string(i);
    r.kind = i % 2 ? detect::ErrorKind::kNoData : detect::ErrorKind::kOutlier;
    const double x = 100.0 * i + 0.1;
    r.polygon = {{{x, 0}, {x + 4, 0}, {x + 4, 4}, {x, 4}}};
    r.buffered_polygon = {{{x - 1, -1}, {x + 5, -1}, {x + 5, 5}, {x - 1, 5}},
                          {{x + 1, 1}, {x + 2, 1}, {x + 2, 2}}};
    r.area_m2 = 16 + i;
    r.buffered_area_m2 = 36.000000000000007;
    r.mean_deviation_m = 1.0 / 3.0;
    r.max_deviation_m = 1.5;
    r.point_count = 10 * i;
    r.roof_height_m = 6.25;
    r.min_roof_height_m = 6;
    r.max_roof_height_m = 6.5;
    r.centroid = {x + 2, 2};
    p.detection.rois.push_back(r);
  }
  p.clusters = {Cluster(0, 0, 5, 5), Cluster(100, 0, 205, 5),
                Cluster(300, 0, 405, 5)};
  p.clusters[0].members = {0};
  p.clusters[1].members = {1, 2};
  p.clusters[2].members = {3, 4};
  for (auto& c : p.clusters) {
    c.min_roof_height_m = 6;
    c.max_roof_height_m = 6.5;
    c.area_m2 = 0.1 + c.members.size();
  }
  return p;
}

void ExpectRoiEq(const detect::Roi& a, const detect::Roi& b) {
  EXPECT_EQ(a.building_id, b.building_id);
  EXPECT_EQ(a.kind, b.kind);
  EXPECT_EQ(a.polygon, b.polygon);
  EXPECT_EQ(a.buffered_polygon, b.buffered_polygon);
  EXPECT_EQ(a.area_m2, b.area_m2);
  EXPECT_EQ(a.buffered_area_m2, b.buffered_area_m2);
  EXPECT_EQ(a.mean_deviation_m, b.mean_deviation_m);
  EXPECT_EQ(a.max_deviation_m, b.max_deviation_m);
  EXPECT_EQ(a.point_count, b.point_count);
  EXPECT_EQ(a.roof_height_m, b.roof_height_m);
  EXPECT_EQ(a.min_roof_height_m, b.min_roof_height_m);
  EXPECT_EQ(a.max_roof_height_m, b.max_roof_height_m);
  EXPECT_EQ(a.centroid, b.centroid);
}

// A tile's input carries exactly its clusters and their member ROIs, and
// the expanded lists are the parent's at those indices (doubles exact:
// the networks are planned from them).
TEST(TileInput, CarriesTheTilesClustersAndRoisExactly) {
  const Parent p = MakeParent();
  TileWork w;
  w.key = {-3, 7};
  w.clusters = {0, 2};
  w.crop_min = {-150.5, -150};
  w.crop_max = {555, 155.25};
  auto in = MakeTileInput(4, w, p.detection, p.clusters);
  ASSERT_THAT(in, IsOk());
  ASSERT_EQ(in->rois.size(), 3u);  // members of clusters 0 and 2
  EXPECT_EQ(in->rois[0].first, 0);
  EXPECT_EQ(in->rois[2].first, 4);
  auto back = TileInputFromJson(TileInputToJson(*in));
  ASSERT_THAT(back, IsOk());
  EXPECT_EQ(back->tile, 4);
  EXPECT_EQ(back->work.key, w.key);
  EXPECT_EQ(back->work.clusters, w.clusters);
  EXPECT_EQ(back->work.crop_min, w.crop_min);
  EXPECT_EQ(back->work.crop_max, w.crop_max);
  EXPECT_EQ(back->roi_count, 5);
  EXPECT_EQ(back->cluster_count, 3);
  detect::DetectionResult d;
  std::vector<detect::RoiCluster> cl;
  ExpandTileInput(*back, &d, &cl);
  ASSERT_EQ(d.rois.size(), 5u);
  ASSERT_EQ(cl.size(), 3u);
  for (const int c : w.clusters) {
    const auto& a = cl[static_cast<size_t>(c)];
    const auto& b = p.clusters[static_cast<size_t>(c)];
    EXPECT_EQ(a.members, b.members);
    EXPECT_EQ(a.min, b.min);
    EXPECT_EQ(a.max, b.max);
    EXPECT_EQ(a.min_roof_height_m, b.min_roof_height_m);
    EXPECT_EQ(a.max_roof_height_m, b.max_roof_height_m);
    EXPECT_EQ(a.area_m2, b.area_m2);
    for (const int m : b.members)
      ExpectRoiEq(d.rois[static_cast<size_t>(m)],
                  p.detection.rois[static_cast<size_t>(m)]);
  }
  // Not this tile's: left empty.
  EXPECT_TRUE(cl[1].members.empty());
  EXPECT_TRUE(d.rois[1].building_id.empty());
  // Indices the parent does not have are refused.
  w.clusters = {3};
  EXPECT_THAT(MakeTileInput(0, w, p.detection, p.clusters),
              StatusIs(absl::StatusCode::kInvalidArgument, HasSubstr("3")));
  Parent broken = MakeParent();
  broken.clusters[0].members = {9};
  w.clusters = {0};
  EXPECT_THAT(MakeTileInput(0, w, broken.detection, broken.clusters),
              StatusIs(absl::StatusCode::kInvalidArgument, HasSubstr("ROI 9")));
}

TEST(TileInput, RefusesMalformedDocuments) {
  const Parent p = MakeParent();
  TileWork w;
  w.clusters = {1, 2};
  w.crop_min = {0, 0};
  w.crop_max = {500, 10};
  const std::string good =
      TileInputToJson(*MakeTileInput(1, w, p.detection, p.clusters));
  ExpectTruncationsRefusedAndBitFlipsSafe(good, TileInputFromJson, 4);
  const auto refuse = [](const std::string& doc, const char* what) {
    EXPECT_THAT(TileInputFromJson(doc),
                StatusIs(absl::StatusCode::kInvalidArgument, HasSubstr(what)))
        << doc;
  };
  const auto with = [&](const std::string& from, const std::string& to) {
    return Replaced(good, from, to);
  };
  refuse("[]", "not an object");
  refuse("nonsense", "not a JSON document");
  refuse(with("\"tile\":1", "\"tile\":-1"), "out of range");
  refuse(with("\"roi_count\":5", "\"roi_count\":2000000"), "out of range");
  refuse(with("\"cluster_count\":3", "\"cluster_count\":2"), "work_clusters");
  refuse(with("\"work_clusters\":[1,2]", "\"work_clusters\":[2,1]"),
         "ascending");
  refuse(with("\"work_clusters\":[1,2]", "\"work_clusters\":[1]"),
         "one per work cluster");
  refuse(with("\"index\":1", "\"index\":7"), "roi_count");
  refuse(with("\"index\":2", "\"index\":1"), "ascending");
  refuse(with("\"members\":[1,2]", "\"members\":[1,0]"),
         "member 0 is not among the rois");
  refuse(with("\"kind\":\"no_data\"", "\"kind\":\"other\""), "kind");
  refuse(with("\"building_id\":\"b1\"", "\"building_id\":1"), "kind");
  refuse(with("\"crop_min\":[0.0,0.0]", "\"crop_min\":[0.0]"), "crop_min");
  refuse(with("\"key\":[0,0]", "\"key\":[0.5,0]"), "key");
  refuse(with("\"area_m2\":17.0", "\"area_m2\":\"17\""), "area_m2");
  refuse(with("\"point_count\":10", "\"point_count\":1e3"), "point_count");
  // Huge arrays are refused by their length before anything is built.
  std::string huge =
      "{\"tile\":0,\"roi_count\":0,\"cluster_count\":0,"
      "\"key\":[0,0],\"work_clusters\":[";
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
