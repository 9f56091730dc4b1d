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

}  // namespace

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
