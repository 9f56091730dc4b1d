#include "core/repair/tiling.h"

#include <algorithm>
#include <cmath>
#include <map>
#include <nlohmann/json.hpp>

#include "core/common/status_macros.h"
#include "core/common/strings.h"

namespace vantage::repair {

absl::StatusOr<TileKey> TileOf(const Eigen::Vector2d& p, double size_m) {
  if (!(size_m > 0) || !std::isfinite(size_m))
    return absl::InvalidArgumentError("tile size must be positive");
  if (!p.allFinite())
    return absl::InvalidArgumentError("tile of a non-finite point");
  const double fx = std::floor(p.x() / size_m), fy = std::floor(p.y() / size_m);
  // Beyond +-2^53 tiles the index is no longer exact; no CRS is that large.
  if (std::abs(fx) > 9e15 || std::abs(fy) > 9e15)
    return absl::InvalidArgumentError("point too far from the CRS origin");
  return TileKey{static_cast<int64_t>(fx), static_cast<int64_t>(fy)};
}

Eigen::Vector2d ClusterReferencePoint(const detect::RoiCluster& c) {
  return 0.5 * (c.min + c.max);
}

absl::StatusOr<std::vector<TileWork>> AssignClustersToTiles(
    const std::vector<detect::RoiCluster>& clusters, double size_m,
    double margin_m) {
  if (!(margin_m >= 0) || !std::isfinite(margin_m))
    return absl::InvalidArgumentError("tile margin must be >= 0");
  // (iy, ix) -> tile: the map orders tiles row by row, south to north.
  std::map<std::pair<int64_t, int64_t>, TileWork> tiles;
  for (size_t c = 0; c < clusters.size(); ++c) {
    const detect::RoiCluster& cl = clusters[c];
    if (!cl.min.allFinite() || !cl.max.allFinite())
      return absl::InvalidArgumentError(
          StrCat("cluster ", c, " has a non-finite box"));
    ASSIGN_OR_RETURN(const TileKey key,
                     TileOf(ClusterReferencePoint(cl), size_m));
    auto [it, inserted] = tiles.try_emplace({key.iy, key.ix});
    TileWork& t = it->second;
    if (inserted) {
      t.key = key;
      t.crop_min = cl.min;
      t.crop_max = cl.max;
    } else {
      t.crop_min = t.crop_min.cwiseMin(cl.min);
      t.crop_max = t.crop_max.cwiseMax(cl.max);
    }
    t.clusters.push_back(static_cast<int>(c));
  }
  std::vector<TileWork> out;
  out.reserve(tiles.size());
  for (auto& [k, t] : tiles) {
    t.crop_min.array() -= margin_m;
    t.crop_max.array() += margin_m;
    out.push_back(std::move(t));
  }
  return out;
}

double RequiredTileMarginM(const RepairParams& params) {
  const double h = std::max(params.camera.MaxHeightForGsd(params.network.gsd_m),
                            params.network.min_relative_height_m);
  const double baseline = (1.0 - params.densify.start_overlap) *
                          params.camera.FootprintAt(h).maxCoeff();
  const double cell =
      std::max(params.surface.dsm_cell_m, params.surface.dilated_cell_m);
  return baseline + params.safety_distance_m + 2 * cell;
}

geometry::PointCloud CropCloud(const geometry::PointCloud& cloud,
                               const Eigen::Vector2d& min,
                               const Eigen::Vector2d& max) {
  geometry::PointCloud out;
  for (size_t i = 0; i < cloud.points.size(); ++i) {
    const Eigen::Vector3d& p = cloud.points[i];
    if (p.x() < min.x() || p.y() < min.y() || p.x() > max.x() ||
        p.y() > max.y())
      continue;
    out.Add(p, i < cloud.classification.size() ? cloud.classification[i]
                                               : geometry::kClassUnclassified);
  }
  return out;
}

namespace {

using nlohmann::json;

constexpr size_t kMaxCount = 1'000'000;

json Vec(const Eigen::Vector3d& v) {
  return json::array({v.x(), v.y(), v.z()});
}

std::string TileViewpointsJsonImpl(const TileViewpoints& t) {
  json rows = json::array();
  for (const ClusterRow& r : t.plan.table) {
    json steps = json::array();
    for (const auto& s : r.steps) {
      steps.push_back({{"overlap", s.overlap},
                       {"viewpoints", s.viewpoints},
                       {"seen_enough", s.seen_enough},
                       {"eligible", s.eligible},
                       {"rate", s.rate},
                       {"verdict", static_cast<int>(s.verdict)}});
    }
    rows.push_back({{"cluster", r.cluster},
                    {"rois", r.rois},
                    {"relative_height_m", r.relative_height_m},
                    {"flying_height_m", r.flying_height_m},
                    {"top_m", r.top_m},
                    {"overlap", r.overlap},
                    {"gsd_m", r.gsd_m},
                    {"gsd_met", r.gsd_met},
                    {"viewpoints", r.viewpoints},
                    {"unsafe_viewpoints_removed", r.unsafe_viewpoints_removed},
                    {"kept_for_inclined_roofs", r.kept_for_inclined_roofs},
                    {"eligible_points", r.eligible_points},
                    {"seen_points", r.seen_points},
                    {"visibility_rate", r.visibility_rate},
                    {"steps", steps}});
  }
  json vps = json::array();
  for (const auto& v : t.plan.viewpoints) {
    vps.push_back({{"position", Vec(v.position)},
                   {"heading_rad", v.heading_rad},
                   {"pitch_rad", v.pitch_rad},
                   {"cluster", v.cluster},
                   {"kept_for_inclined_roof", v.kept_for_inclined_roof}});
  }
  return json{{"tile", t.tile},
              {"clusters", t.clusters},
              {"rows", rows},
              {"viewpoints", vps},
              {"unsafe_viewpoints_removed", t.plan.unsafe_viewpoints_removed},
              {"seconds", t.seconds},
              {"setup_seconds", t.setup_seconds},
              {"cropped_points", t.cropped_points},
              {"worker", t.worker}}
      .dump();
}

// Typed member access that reports the path of the first bad member.
class Reader {
 public:
  explicit Reader(std::string path) : path_(std::move(path)) {}

  absl::StatusOr<const json*> Member(const json& o, const char* name) const {
    if (!o.is_object())
      return absl::InvalidArgumentError(StrCat(path_, ": not an object"));
    const auto it = o.find(name);
    if (it == o.end())
      return absl::InvalidArgumentError(
          StrCat(path_, ": missing member '", name, "'"));
    return &*it;
  }
  absl::StatusOr<double> Double(const json& o, const char* name) const {
    ASSIGN_OR_RETURN(const json* m, Member(o, name));
    if (!m->is_number() || !std::isfinite(m->get<double>()))
      return absl::InvalidArgumentError(
          StrCat(path_, ".", name, ": not a finite number"));
    return m->get<double>();
  }
  absl::StatusOr<int> Int(const json& o, const char* name) const {
    ASSIGN_OR_RETURN(const json* m, Member(o, name));
    if (!m->is_number_integer() || m->get<int64_t>() < -(int64_t{1} << 31) ||
        m->get<int64_t>() >= (int64_t{1} << 31))
      return absl::InvalidArgumentError(
          StrCat(path_, ".", name, ": not a 32-bit integer"));
    return m->get<int>();
  }
  absl::StatusOr<int64_t> Int64(const json& o, const char* name) const {
    ASSIGN_OR_RETURN(const json* m, Member(o, name));
    if (!m->is_number_integer())
      return absl::InvalidArgumentError(
          StrCat(path_, ".", name, ": not an integer"));
    return m->get<int64_t>();
  }
  absl::StatusOr<bool> Bool(const json& o, const char* name) const {
    ASSIGN_OR_RETURN(const json* m, Member(o, name));
    if (!m->is_boolean())
      return absl::InvalidArgumentError(
          StrCat(path_, ".", name, ": not a boolean"));
    return m->get<bool>();
  }
  absl::StatusOr<const json*> Array(const json& o, const char* name) const {
    ASSIGN_OR_RETURN(const json* m, Member(o, name));
    if (!m->is_array() || m->size() > kMaxCount)
      return absl::InvalidArgumentError(
          StrCat(path_, ".", name, ": not an array of at most 10^6 items"));
    return m;
  }
  absl::StatusOr<std::vector<int>> Ints(const json& o, const char* name) const {
    ASSIGN_OR_RETURN(const json* a, Array(o, name));
    std::vector<int> out;
    out.reserve(a->size());
    for (const json& e : *a) {
      if (!e.is_number_integer() || e.get<int64_t>() < 0 ||
          e.get<int64_t>() >= (int64_t{1} << 31))
        return absl::InvalidArgumentError(
            StrCat(path_, ".", name, ": not a list of indices"));
      out.push_back(e.get<int>());
    }
    return out;
  }
  Reader At(const char* name, size_t i) const {
    return Reader(StrCat(path_, ".", name, "[", i, "]"));
  }

 private:
  std::string path_;
};

absl::StatusOr<TileViewpoints> Parse(const json& doc) {
  const Reader r("tile");
  TileViewpoints t;
  ASSIGN_OR_RETURN(t.tile, r.Int(doc, "tile"));
  ASSIGN_OR_RETURN(t.clusters, r.Ints(doc, "clusters"));
  ASSIGN_OR_RETURN(t.plan.unsafe_viewpoints_removed,
                   r.Int(doc, "unsafe_viewpoints_removed"));
  ASSIGN_OR_RETURN(t.seconds, r.Double(doc, "seconds"));
  ASSIGN_OR_RETURN(t.setup_seconds, r.Double(doc, "setup_seconds"));
  ASSIGN_OR_RETURN(t.cropped_points, r.Int64(doc, "cropped_points"));
  ASSIGN_OR_RETURN(const json* worker, r.Member(doc, "worker"));
  if (!worker->is_string())
    return absl::InvalidArgumentError("tile.worker: not a string");
  t.worker = worker->get<std::string>();
  ASSIGN_OR_RETURN(const json* rows, r.Array(doc, "rows"));
  for (size_t i = 0; i < rows->size(); ++i) {
    const json& o = (*rows)[i];
    const Reader rr = r.At("rows", i);
    ClusterRow row;
    ASSIGN_OR_RETURN(row.cluster, rr.Int(o, "cluster"));
    ASSIGN_OR_RETURN(row.rois, rr.Ints(o, "rois"));
    ASSIGN_OR_RETURN(row.relative_height_m, rr.Double(o, "relative_height_m"));
    ASSIGN_OR_RETURN(row.flying_height_m, rr.Double(o, "flying_height_m"));
    ASSIGN_OR_RETURN(row.top_m, rr.Double(o, "top_m"));
    ASSIGN_OR_RETURN(row.overlap, rr.Double(o, "overlap"));
    ASSIGN_OR_RETURN(row.gsd_m, rr.Double(o, "gsd_m"));
    ASSIGN_OR_RETURN(row.gsd_met, rr.Bool(o, "gsd_met"));
    ASSIGN_OR_RETURN(row.viewpoints, rr.Int(o, "viewpoints"));
    ASSIGN_OR_RETURN(row.unsafe_viewpoints_removed,
                     rr.Int(o, "unsafe_viewpoints_removed"));
    ASSIGN_OR_RETURN(row.kept_for_inclined_roofs,
                     rr.Int(o, "kept_for_inclined_roofs"));
    ASSIGN_OR_RETURN(row.eligible_points, rr.Int(o, "eligible_points"));
    ASSIGN_OR_RETURN(row.seen_points, rr.Int(o, "seen_points"));
    ASSIGN_OR_RETURN(row.visibility_rate, rr.Double(o, "visibility_rate"));
    ASSIGN_OR_RETURN(const json* steps, rr.Array(o, "steps"));
    for (size_t k = 0; k < steps->size(); ++k) {
      const json& so = (*steps)[k];
      const Reader sr = rr.At("steps", k);
      viewpoints::DensifyStep s;
      ASSIGN_OR_RETURN(s.overlap, sr.Double(so, "overlap"));
      ASSIGN_OR_RETURN(s.viewpoints, sr.Int(so, "viewpoints"));
      ASSIGN_OR_RETURN(s.seen_enough, sr.Int(so, "seen_enough"));
      ASSIGN_OR_RETURN(s.eligible, sr.Int(so, "eligible"));
      ASSIGN_OR_RETURN(s.rate, sr.Double(so, "rate"));
      ASSIGN_OR_RETURN(const int verdict, sr.Int(so, "verdict"));
      if (verdict < 0 ||
          verdict >
              static_cast<int>(viewpoints::DensifyVerdict::kTooManyViewpoints))
        return absl::InvalidArgumentError(
            StrCat("tile.rows[", i, "].steps[", k, "].verdict: unknown"));
      s.verdict = static_cast<viewpoints::DensifyVerdict>(verdict);
      row.steps.push_back(s);
    }
    t.plan.table.push_back(std::move(row));
  }
  ASSIGN_OR_RETURN(const json* vps, r.Array(doc, "viewpoints"));
  for (size_t i = 0; i < vps->size(); ++i) {
    const json& o = (*vps)[i];
    const Reader vr = r.At("viewpoints", i);
    viewpoints::Viewpoint v;
    ASSIGN_OR_RETURN(const json* pos, vr.Member(o, "position"));
    if (!pos->is_array() || pos->size() != 3)
      return absl::InvalidArgumentError(
          StrCat("tile.viewpoints[", i, "].position: not 3 numbers"));
    for (int k = 0; k < 3; ++k) {
      const json& c = (*pos)[static_cast<size_t>(k)];
      if (!c.is_number() || !std::isfinite(c.get<double>()))
        return absl::InvalidArgumentError(
            StrCat("tile.viewpoints[", i, "].position: not 3 numbers"));
      v.position[k] = c.get<double>();
    }
    ASSIGN_OR_RETURN(v.heading_rad, vr.Double(o, "heading_rad"));
    ASSIGN_OR_RETURN(v.pitch_rad, vr.Double(o, "pitch_rad"));
    ASSIGN_OR_RETURN(v.cluster, vr.Int(o, "cluster"));
    ASSIGN_OR_RETURN(v.kept_for_inclined_roof,
                     vr.Bool(o, "kept_for_inclined_roof"));
    t.plan.viewpoints.push_back(v);
  }
  return t;
}

json Vec2(const Eigen::Vector2d& v) { return json::array({v.x(), v.y()}); }

json Rings(const std::vector<geometry::Ring2>& rings) {
  json out = json::array();
  for (const auto& ring : rings) {
    json r = json::array();
    for (const auto& p : ring) r.push_back(Vec2(p));
    out.push_back(std::move(r));
  }
  return out;
}

json ClusterJson(const detect::RoiCluster& c) {
  return {{"members", c.members},
          {"min", Vec2(c.min)},
          {"max", Vec2(c.max)},
          {"min_roof_height_m", c.min_roof_height_m},
          {"max_roof_height_m", c.max_roof_height_m},
          {"area_m2", c.area_m2}};
}

json RoiJson(int index, const detect::Roi& r) {
  return {
      {"index", index},
      {"building_id", r.building_id},
      {"kind", r.kind == detect::ErrorKind::kNoData ? "no_data" : "outlier"},
      {"polygon", Rings(r.polygon)},
      {"buffered_polygon", Rings(r.buffered_polygon)},
      {"area_m2", r.area_m2},
      {"buffered_area_m2", r.buffered_area_m2},
      {"mean_deviation_m", r.mean_deviation_m},
      {"max_deviation_m", r.max_deviation_m},
      {"point_count", r.point_count},
      {"roof_height_m", r.roof_height_m},
      {"min_roof_height_m", r.min_roof_height_m},
      {"max_roof_height_m", r.max_roof_height_m},
      {"centroid", Vec2(r.centroid)}};
}

absl::StatusOr<Eigen::Vector2d> ParseVec2(const json& v,
                                          const std::string& path) {
  if (!v.is_array() || v.size() != 2 || !v[0].is_number() ||
      !v[1].is_number() || !std::isfinite(v[0].get<double>()) ||
      !std::isfinite(v[1].get<double>()))
    return absl::InvalidArgumentError(StrCat(path, ": not 2 finite numbers"));
  return Eigen::Vector2d(v[0].get<double>(), v[1].get<double>());
}

absl::StatusOr<Eigen::Vector2d> Vec2Member(const Reader& r, const json& o,
                                           const char* name,
                                           const std::string& path) {
  ASSIGN_OR_RETURN(const json* m, r.Member(o, name));
  return ParseVec2(*m, StrCat(path, ".", name));
}

absl::StatusOr<std::vector<geometry::Ring2>> ParseRings(
    const Reader& r, const json& o, const char* name, const std::string& path) {
  ASSIGN_OR_RETURN(const json* a, r.Array(o, name));
  std::vector<geometry::Ring2> out;
  size_t total = 0;
  for (size_t i = 0; i < a->size(); ++i) {
    const json& ring = (*a)[i];
    if (!ring.is_array() || (total += ring.size()) > kMaxCount)
      return absl::InvalidArgumentError(StrCat(path, ".", name, "[", i,
                                               "]: not a ring of at most 10^6 "
                                               "points"));
    geometry::Ring2 out_ring;
    out_ring.reserve(ring.size());
    for (size_t k = 0; k < ring.size(); ++k) {
      ASSIGN_OR_RETURN(
          const Eigen::Vector2d p,
          ParseVec2(ring[k], StrCat(path, ".", name, "[", i, "][", k, "]")));
      out_ring.push_back(p);
    }
    out.push_back(std::move(out_ring));
  }
  return out;
}

absl::StatusOr<detect::RoiCluster> ParseCluster(const Reader& r, const json& o,
                                                const std::string& path) {
  detect::RoiCluster c;
  ASSIGN_OR_RETURN(c.members, r.Ints(o, "members"));
  ASSIGN_OR_RETURN(c.min, Vec2Member(r, o, "min", path));
  ASSIGN_OR_RETURN(c.max, Vec2Member(r, o, "max", path));
  ASSIGN_OR_RETURN(c.min_roof_height_m, r.Double(o, "min_roof_height_m"));
  ASSIGN_OR_RETURN(c.max_roof_height_m, r.Double(o, "max_roof_height_m"));
  ASSIGN_OR_RETURN(c.area_m2, r.Double(o, "area_m2"));
  return c;
}

absl::StatusOr<std::pair<int, detect::Roi>> ParseRoi(const Reader& r,
                                                     const json& o,
                                                     const std::string& path) {
  std::pair<int, detect::Roi> out;
  detect::Roi& roi = out.second;
  ASSIGN_OR_RETURN(out.first, r.Int(o, "index"));
  ASSIGN_OR_RETURN(const json* id, r.Member(o, "building_id"));
  ASSIGN_OR_RETURN(const json* kind, r.Member(o, "kind"));
  if (!id->is_string() || !kind->is_string() ||
      (*kind != "no_data" && *kind != "outlier"))
    return absl::InvalidArgumentError(
        StrCat(path, ": building_id or kind not a known string"));
  roi.building_id = id->get<std::string>();
  roi.kind = *kind == "no_data" ? detect::ErrorKind::kNoData
                                : detect::ErrorKind::kOutlier;
  ASSIGN_OR_RETURN(roi.polygon, ParseRings(r, o, "polygon", path));
  ASSIGN_OR_RETURN(roi.buffered_polygon,
                   ParseRings(r, o, "buffered_polygon", path));
  ASSIGN_OR_RETURN(roi.area_m2, r.Double(o, "area_m2"));
  ASSIGN_OR_RETURN(roi.buffered_area_m2, r.Double(o, "buffered_area_m2"));
  ASSIGN_OR_RETURN(roi.mean_deviation_m, r.Double(o, "mean_deviation_m"));
  ASSIGN_OR_RETURN(roi.max_deviation_m, r.Double(o, "max_deviation_m"));
  ASSIGN_OR_RETURN(roi.point_count, r.Int(o, "point_count"));
  ASSIGN_OR_RETURN(roi.roof_height_m, r.Double(o, "roof_height_m"));
  ASSIGN_OR_RETURN(roi.min_roof_height_m, r.Double(o, "min_roof_height_m"));
  ASSIGN_OR_RETURN(roi.max_roof_height_m, r.Double(o, "max_roof_height_m"));
  ASSIGN_OR_RETURN(roi.centroid, Vec2Member(r, o, "centroid", path));
  return out;
}

absl::StatusOr<TileInput> ParseTileInput(const json& doc) {
  const Reader r("tile_input");
  TileInput in;
  ASSIGN_OR_RETURN(in.tile, r.Int(doc, "tile"));
  ASSIGN_OR_RETURN(in.roi_count, r.Int(doc, "roi_count"));
  ASSIGN_OR_RETURN(in.cluster_count, r.Int(doc, "cluster_count"));
  if (in.tile < 0 || in.roi_count < 0 || in.cluster_count < 0 ||
      static_cast<size_t>(in.roi_count) > kMaxCount ||
      static_cast<size_t>(in.cluster_count) > kMaxCount)
    return absl::InvalidArgumentError(
        "tile_input: tile, roi_count or cluster_count out of range");
  ASSIGN_OR_RETURN(const json* key, r.Member(doc, "key"));
  if (!key->is_array() || key->size() != 2 || !(*key)[0].is_number_integer() ||
      !(*key)[1].is_number_integer())
    return absl::InvalidArgumentError("tile_input.key: not 2 integers");
  in.work.key = {(*key)[0].get<int64_t>(), (*key)[1].get<int64_t>()};
  ASSIGN_OR_RETURN(in.work.clusters, r.Ints(doc, "work_clusters"));
  ASSIGN_OR_RETURN(in.work.crop_min,
                   Vec2Member(r, doc, "crop_min", "tile_input"));
  ASSIGN_OR_RETURN(in.work.crop_max,
                   Vec2Member(r, doc, "crop_max", "tile_input"));
  for (size_t k = 0; k < in.work.clusters.size(); ++k) {
    if (in.work.clusters[k] >= in.cluster_count ||
        (k > 0 && in.work.clusters[k] <= in.work.clusters[k - 1]))
      return absl::InvalidArgumentError(
          "tile_input.work_clusters: not ascending indices below "
          "cluster_count");
  }
  ASSIGN_OR_RETURN(const json* clusters, r.Array(doc, "clusters"));
  if (clusters->size() != in.work.clusters.size())
    return absl::InvalidArgumentError(
        "tile_input.clusters: not one per work cluster");
  for (size_t i = 0; i < clusters->size(); ++i) {
    const std::string path = StrCat("tile_input.clusters[", i, "]");
    ASSIGN_OR_RETURN(detect::RoiCluster c,
                     ParseCluster(Reader(path), (*clusters)[i], path));
    in.clusters.push_back(std::move(c));
  }
  ASSIGN_OR_RETURN(const json* rois, r.Array(doc, "rois"));
  for (size_t i = 0; i < rois->size(); ++i) {
    const std::string path = StrCat("tile_input.rois[", i, "]");
    ASSIGN_OR_RETURN(auto roi, ParseRoi(Reader(path), (*rois)[i], path));
    if (roi.first < 0 || roi.first >= in.roi_count ||
        (!in.rois.empty() && roi.first <= in.rois.back().first))
      return absl::InvalidArgumentError(
          StrCat(path, ".index: not ascending below roi_count"));
    in.rois.push_back(std::move(roi));
  }
  for (size_t i = 0; i < in.clusters.size(); ++i) {
    for (const int m : in.clusters[i].members) {
      const auto it =
          std::lower_bound(in.rois.begin(), in.rois.end(), m,
                           [](const auto& a, int b) { return a.first < b; });
      if (it == in.rois.end() || it->first != m)
        return absl::InvalidArgumentError(StrCat("tile_input.clusters[", i,
                                                 "]: member ", m,
                                                 " is not among the rois"));
    }
  }
  return in;
}

}  // namespace

absl::StatusOr<TileInput> MakeTileInput(
    int tile, const TileWork& work, const detect::DetectionResult& detection,
    const std::vector<detect::RoiCluster>& clusters) {
  TileInput in;
  in.tile = tile;
  in.work = work;
  in.roi_count = static_cast<int>(detection.rois.size());
  in.cluster_count = static_cast<int>(clusters.size());
  std::vector<int> members;
  for (const int c : work.clusters) {
    if (c < 0 || static_cast<size_t>(c) >= clusters.size())
      return absl::InvalidArgumentError(
          StrCat("cluster ", c, " is not one of the ", clusters.size()));
    in.clusters.push_back(clusters[static_cast<size_t>(c)]);
    for (const int m : clusters[static_cast<size_t>(c)].members) {
      if (m < 0 || static_cast<size_t>(m) >= detection.rois.size())
        return absl::InvalidArgumentError(
            StrCat("ROI ", m, " is not one of the ", detection.rois.size()));
      members.push_back(m);
    }
  }
  std::sort(members.begin(), members.end());
  members.erase(std::unique(members.begin(), members.end()), members.end());
  for (const int m : members)
    in.rois.emplace_back(m, detection.rois[static_cast<size_t>(m)]);
  return in;
}

void ExpandTileInput(const TileInput& in, detect::DetectionResult* detection,
                     std::vector<detect::RoiCluster>* clusters) {
  detection->rois.assign(static_cast<size_t>(in.roi_count), detect::Roi{});
  for (const auto& [i, roi] : in.rois)
    detection->rois[static_cast<size_t>(i)] = roi;
  clusters->assign(static_cast<size_t>(in.cluster_count), detect::RoiCluster{});
  for (size_t k = 0; k < in.work.clusters.size() && k < in.clusters.size(); ++k)
    (*clusters)[static_cast<size_t>(in.work.clusters[k])] = in.clusters[k];
}

std::string TileInputToJson(const TileInput& in) {
  json clusters = json::array(), rois = json::array();
  for (const auto& c : in.clusters) clusters.push_back(ClusterJson(c));
  for (const auto& [i, roi] : in.rois) rois.push_back(RoiJson(i, roi));
  return json{{"tile", in.tile},
              {"key", json::array({in.work.key.ix, in.work.key.iy})},
              {"work_clusters", in.work.clusters},
              {"crop_min", Vec2(in.work.crop_min)},
              {"crop_max", Vec2(in.work.crop_max)},
              {"roi_count", in.roi_count},
              {"cluster_count", in.cluster_count},
              {"clusters", clusters},
              {"rois", rois}}
      .dump();
}

absl::StatusOr<TileInput> TileInputFromJson(std::string_view text) {
  json doc = json::parse(text, nullptr, /*allow_exceptions=*/false);
  if (doc.is_discarded())
    return absl::InvalidArgumentError("tile_input: not a JSON document");
  return ParseTileInput(doc);
}

std::string TileViewpointsToJson(const TileViewpoints& t) {
  return TileViewpointsJsonImpl(t);
}

absl::StatusOr<TileViewpoints> TileViewpointsFromJson(std::string_view text) {
  json doc = json::parse(text, nullptr, /*allow_exceptions=*/false);
  if (doc.is_discarded())
    return absl::InvalidArgumentError("tile: not a JSON document");
  return Parse(doc);
}

absl::StatusOr<ViewpointPlan> MergeTileViewpoints(
    int cluster_count, const std::vector<TileViewpoints>& tiles) {
  if (cluster_count < 0)
    return absl::InvalidArgumentError("negative cluster count");
  const size_t n = static_cast<size_t>(cluster_count);
  std::vector<const ClusterRow*> row_of(n, nullptr);
  std::vector<int> tile_of(n, -1);
  std::vector<std::vector<const viewpoints::Viewpoint*>> vps_of(n);
  for (const TileViewpoints& t : tiles) {
    if (t.plan.table.size() != t.clusters.size())
      return absl::InvalidArgumentError(
          StrCat("tile ", t.tile, " has ", t.plan.table.size(), " rows for ",
                 t.clusters.size(), " clusters"));
    for (size_t k = 0; k < t.clusters.size(); ++k) {
      const int c = t.clusters[k];
      if (c < 0 || static_cast<size_t>(c) >= n)
        return absl::InvalidArgumentError(StrCat(
            "tile ", t.tile, " names cluster ", c, " of ", cluster_count));
      if (tile_of[static_cast<size_t>(c)] >= 0)
        return absl::InvalidArgumentError(
            StrCat("cluster ", c, " is in tiles ",
                   tile_of[static_cast<size_t>(c)], " and ", t.tile));
      if (t.plan.table[k].cluster != c)
        return absl::InvalidArgumentError(
            StrCat("tile ", t.tile, " row ", k, " is cluster ",
                   t.plan.table[k].cluster, ", not ", c));
      tile_of[static_cast<size_t>(c)] = t.tile;
      row_of[static_cast<size_t>(c)] = &t.plan.table[k];
    }
    for (const auto& v : t.plan.viewpoints) {
      if (v.cluster < 0 || static_cast<size_t>(v.cluster) >= n ||
          tile_of[static_cast<size_t>(v.cluster)] != t.tile ||
          !std::binary_search(t.clusters.begin(), t.clusters.end(), v.cluster))
        return absl::InvalidArgumentError(
            StrCat("tile ", t.tile, " has a viewpoint of cluster ", v.cluster,
                   ", which it does not own"));
      vps_of[static_cast<size_t>(v.cluster)].push_back(&v);
    }
  }
  ViewpointPlan out;
  for (size_t c = 0; c < n; ++c) {
    if (row_of[c] == nullptr)
      return absl::InvalidArgumentError(
          StrCat("cluster ", c, " is in no tile"));
    out.table.push_back(*row_of[c]);
    for (const auto* v : vps_of[c]) out.viewpoints.push_back(*v);
  }
  for (const TileViewpoints& t : tiles)
    out.unsafe_viewpoints_removed += t.plan.unsafe_viewpoints_removed;
  return out;
}

}  // namespace vantage::repair
