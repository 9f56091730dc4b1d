// District `repair` split into tile sub-jobs (docs/district.md) on 1, 2
// and 4 vantaged replicas sharing one SQLite store and data dir, against
// the same job untiled on one replica.
//
// The district is synthetic: LoD2 blocks (flat-roofed boxes with roof,
// wall and ground surfaces) on a grid, an AHN-like LiDAR sampled from
// their roofs (class 6) and the ground between them (class 2), and every
// k-th building with a defect: alternately a 4 x 4 m patch raised 1.5 m
// (an outlier: a storey the model misses) or a 4 x 4 m patch without
// returns (no-data). Written to temp files (CityJSON, LAS 1.2) and
// uploaded like a client would.
//
//   district_bench [--km2 4] [--buildings-per-km2 400] [--roof-density 8]
//                  [--ground-density 0.5] [--error-every 8] [--tile-m 1000]
//                  [--margin-m 0 (the job's default)] [--dsm-cell 2]
//                  [--replicas 1,2,4]
//
// On this machine the replicas share 2 cores, so wall times do not show
// the split; the table reports what does: the work each replica did (the
// sum of its tiles' run times), the fan-in (the parent's own work: load,
// detect, the district's obstacle surface and the route), the overhead
// per sub-job (submit + lease + complete with the artifact, from the
// store's timestamps, and the setup every tile repeats: reading the
// scenes and the detection) and the projected speed-up = serial time /
// (max replica busy time + fan-in), each replica charged the first run's
// (1 replica's) times of the tiles it ran: on dedicated cores its tiles
// would take what they take without competing.

#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <fstream>
#include <map>
#include <memory>
#include <random>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include "tests/integration/client.h"
#include "tests/integration/daemon.h"
#include "tests/support/boxes_cityjson.h"
#include "tests/support/laz_encoder.h"
#include "tests/support/temp_dir.h"

using namespace vantage;
using testing::Box;
using testing::Client;
using testing::Daemon;

namespace {

struct Options {
  double km2 = 4;
  double buildings_per_km2 = 400;
  double roof_density = 8;
  double ground_density = 0.5;
  int error_every = 8;
  double tile_m = 1000;
  double margin_m = 0;  // 0: the job's default
  double dsm_cell = 2;
  std::vector<int> replicas = {1, 2, 4};
};

// RD New coordinates near Delft: valid in EPSG:28992 / 7415 and small
// enough for LAS's 0.01 m integers.
constexpr double kX0 = 84000, kY0 = 445000;

void AddRecord(std::vector<char>* rec, double x, double y, double z,
               uint8_t cls) {
  char r[20] = {0};
  const int32_t xi = static_cast<int32_t>(std::lround(x * 100));
  const int32_t yi = static_cast<int32_t>(std::lround(y * 100));
  const int32_t zi = static_cast<int32_t>(std::lround(z * 100));
  std::memcpy(r, &xi, 4);
  std::memcpy(r + 4, &yi, 4);
  std::memcpy(r + 8, &zi, 4);
  r[14] = 0x09;  // return 1 of 1
  r[15] = static_cast<char>(cls);
  rec->insert(rec->end(), r, r + 20);
}

struct District {
  std::string city, las;
  size_t buildings = 0, points = 0, defects = 0;
};

District Generate(const Options& o) {
  std::mt19937_64 rng(42);
  std::uniform_real_distribution<double> u(0, 1);
  const double side = 1000 * std::sqrt(o.km2);
  const double spacing = 1000 / std::sqrt(o.buildings_per_km2);
  const int n = static_cast<int>(side / spacing);
  std::vector<Box> boxes;
  for (int j = 0; j < n; ++j) {
    for (int i = 0; i < n; ++i) {
      const double w = 12 + 12 * u(rng), d = 10 + 10 * u(rng);
      const double cx = kX0 + (i + 0.5) * spacing,
                   cy = kY0 + (j + 0.5) * spacing;
      boxes.push_back({{cx - w / 2, cy - d / 2, 0},
                       {cx + w / 2, cy + d / 2, 6 + 14 * u(rng)}});
    }
  }
  District out;
  out.buildings = boxes.size();
  std::vector<char> rec;
  std::poisson_distribution<int> roof_n(1.0);
  for (size_t b = 0; b < boxes.size(); ++b) {
    const Box& bx = boxes[b];
    const bool defect = o.error_every > 0 && b % o.error_every == 0;
    const bool raised = defect && (b / o.error_every) % 2 == 0;
    out.defects += defect;
    const double x0 = bx.lo.x(), y0 = bx.lo.y(), x1 = bx.hi.x(), y1 = bx.hi.y();
    const double px = 0.5 * (x0 + x1), py = 0.5 * (y0 + y1);
    const long count = std::lround((x1 - x0) * (y1 - y0) * o.roof_density);
    for (long k = 0; k < count; ++k) {
      const double x = x0 + (x1 - x0) * u(rng);
      const double y = y0 + (y1 - y0) * u(rng);
      double z = bx.hi.z() + 0.03 * (u(rng) - 0.5);
      const bool in_patch = std::abs(x - px) < 2 && std::abs(y - py) < 2;
      if (defect && in_patch) {
        if (!raised) continue;  // no returns: a no-data region
        z += 1.5;
      }
      AddRecord(&rec, x, y, z, 6);
    }
  }
  // Ground: every cell of a spacing grid outside the footprints.
  const long ground = std::lround(side * side * o.ground_density);
  for (long k = 0; k < ground; ++k) {
    const double x = kX0 + side * u(rng), y = kY0 + side * u(rng);
    const int i = static_cast<int>((x - kX0) / spacing);
    const int j = static_cast<int>((y - kY0) / spacing);
    if (i < n && j < n) {
      const Box& bx = boxes[static_cast<size_t>(j * n + i)];
      if (x > bx.lo.x() && x < bx.hi.x() && y > bx.lo.y() && y < bx.hi.y())
        continue;
    }
    AddRecord(&rec, x, y, 0.02 * (u(rng) - 0.5), 2);
  }
  out.points = rec.size() / 20;
  out.city = testing::BoxesCityJson(boxes);
  out.las = testing::MakeLas(0, 20, rec);
  return out;
}

double Seconds(const google::protobuf::Timestamp& t) {
  return static_cast<double>(t.seconds()) + t.nanos() * 1e-9;
}

std::string Replica(const std::string& worker) {
  return worker.substr(0, worker.rfind('/'));
}

std::string StartedBy(Client& c, const std::string& job) {
  std::vector<v1::JobEvent> events;
  c.Watch(job, 0, &events, 2, std::chrono::seconds(5));
  for (const auto& e : events) {
    const std::string& m = e.state().message();
    const size_t at = m.find("started by ");
    if (e.has_state() && at != std::string::npos)
      return Replica(m.substr(at + 11));
  }
  return "";
}

v1::Job RunJob(Client& c, const v1::SubmitJobRequest& req) {
  v1::SubmitJobResponse resp;
  if (!c.Submit(req, &resp).ok()) {
    std::fprintf(stderr, "submit failed\n");
    std::exit(1);
  }
  v1::Job j;
  c.WaitFor(
      resp.job().id(),
      [](const v1::Job& x) {
        return x.state() == v1::JOB_STATE_SUCCEEDED ||
               x.state() == v1::JOB_STATE_FAILED ||
               x.state() == v1::JOB_STATE_CANCELLED;
      },
      std::chrono::hours(2), &j);
  if (j.state() != v1::JOB_STATE_SUCCEEDED) {
    std::fprintf(stderr, "job %s ended %s: %s\n", j.id().c_str(),
                 v1::JobState_Name(j.state()).c_str(), j.error().c_str());
    std::exit(1);
  }
  return j;
}

double Stage(const v1::RepairResult& r, const std::string& name) {
  for (const auto& s : r.stages())
    if (s.stage() == name) return s.seconds();
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  Options o;
  for (int i = 1; i + 1 < argc; i += 2) {
    const std::string a = argv[i], v = argv[i + 1];
    if (a == "--km2")
      o.km2 = std::stod(v);
    else if (a == "--buildings-per-km2")
      o.buildings_per_km2 = std::stod(v);
    else if (a == "--roof-density")
      o.roof_density = std::stod(v);
    else if (a == "--ground-density")
      o.ground_density = std::stod(v);
    else if (a == "--error-every")
      o.error_every = std::stoi(v);
    else if (a == "--tile-m")
      o.tile_m = std::stod(v);
    else if (a == "--margin-m")
      o.margin_m = std::stod(v);
    else if (a == "--dsm-cell")
      o.dsm_cell = std::stod(v);
    else if (a == "--replicas") {
      o.replicas.clear();
      std::stringstream ss(v);
      for (std::string t; std::getline(ss, t, ',');)
        o.replicas.push_back(std::stoi(t));
    } else {
      std::fprintf(stderr, "unknown option %s\n", a.c_str());
      return 2;
    }
  }
  const auto t0 = std::chrono::steady_clock::now();
  const District d = Generate(o);
  std::printf(
      "district %.1f km^2: %zu buildings (%zu with a defect), %zu points, "
      "generated in %.1f s\n",
      o.km2, d.buildings, d.defects, d.points,
      std::chrono::duration<double>(std::chrono::steady_clock::now() - t0)
          .count());
  testing::TempDir dir;
  {
    std::ofstream(dir.File("district.city.json")) << d.city;
    std::ofstream(dir.File("district.las"), std::ios::binary) << d.las;
  }
  const int max_r = *std::max_element(o.replicas.begin(), o.replicas.end());
  std::vector<std::unique_ptr<Daemon>> daemons;
  for (int r = 0; r < max_r; ++r) {
    const std::string link = dir.File("data-" + std::to_string(r));
    if (r > 0) ::symlink(dir.File("data-0").c_str(), link.c_str());
    daemons.push_back(std::make_unique<Daemon>(
        link,
        std::vector<std::string>{"--workers", "1", "--max-upload-mb", "4096"}));
  }
  if (!daemons[0]->Start()) {
    std::fprintf(stderr, "vantaged did not start:\n%s\n",
                 daemons[0]->Log().c_str());
    return 1;
  }
  Client c(daemons[0]->Channel());
  v1::Scene city, cloud;
  if (!c.Upload(d.city, v1::SCENE_KIND_CITY_MODEL, "EPSG:7415",
                "district.city.json", &city, 1 << 20)
           .ok() ||
      !c.Upload(d.las, v1::SCENE_KIND_POINT_CLOUD, "EPSG:28992", "district.las",
                &cloud, 1 << 20)
           .ok()) {
    std::fprintf(stderr, "upload failed\n");
    return 1;
  }
  const auto request = [&](double tile) {
    v1::SubmitJobRequest req;
    req.set_type(v1::JOB_TYPE_REPAIR);
    req.add_scene_ids(city.id());
    req.add_scene_ids(cloud.id());
    v1::RepairParams* p = req.mutable_repair();
    p->set_seed(1);
    p->set_dsm_cell_m(o.dsm_cell);
    p->set_dilated_cell_m(o.dsm_cell);
    p->set_ga_generations(100);  // the paper's baseline, not the flown tour
    if (tile > 0) p->set_tile_size_m(tile);
    if (tile > 0 && o.margin_m > 0) p->set_tile_margin_m(o.margin_m);
    return req;
  };

  // Serial: the untiled job on one replica.
  const v1::Job serial = RunJob(c, request(0));
  const auto& sr = serial.result().repair();
  const double serial_s =
      Seconds(serial.finished_at()) - Seconds(serial.started_at());
  std::string serial_rois;
  c.Artifact(serial.id(), "rois.json", &serial_rois);
  std::printf(
      "serial (1 replica, untiled): %.1f s; %d ROIs, %d clusters, %d "
      "viewpoints, flight %.0f m; stages:",
      serial_s, sr.roi_count(), sr.cluster_count(), sr.viewpoint_count(),
      sr.flight_length_m());
  for (const auto& s : sr.stages())
    std::printf(" %s %.1f", s.stage().c_str(), s.seconds());
  std::printf("\n\n");

  std::printf(
      "| replicas | tiles | wall s | parent's replica busy s | other replicas "
      "busy s (tiles) | fan-in s | setup per tile ms | protocol per tile ms | "
      "projected speed-up | same ROIs | flight m (vs serial) |\n"
      "|---|---|---|---|---|---|---|---|---|---|---|\n");
  // The first run's tile and fan-in times (its replicas compete least for
  // the 2 cores): the projection charges each replica the tiles it ran at
  // those times, so that it shows the split, not this machine's sharing.
  std::vector<double> base_tile_s;
  double base_fan_in = 0;
  int started = 1;
  for (const int n : o.replicas) {
    while (started < n) {
      if (!daemons[static_cast<size_t>(started)]->Start()) {
        std::fprintf(stderr, "replica %d did not start\n", started);
        return 1;
      }
      ++started;
    }
    while (started > n) daemons[static_cast<size_t>(--started)]->Terminate();
    const v1::Job j = RunJob(c, request(o.tile_m));
    const auto& r = j.result().repair();
    const std::string parent_replica = StartedBy(c, j.id());
    std::map<std::string, std::pair<double, int>> busy;  // replica -> s, tiles
    double setup = 0, protocol = 0, first_created = 1e300, last_created = 0;
    for (const auto& t : r.tiles()) {
      auto& b = busy[Replica(t.worker())];
      b.first += t.seconds();
      ++b.second;
      setup += t.setup_seconds();
      v1::Job tj;
      c.GetJob(t.job_id(), &tj);
      protocol +=
          Seconds(tj.finished_at()) - Seconds(tj.started_at()) - t.seconds();
      first_created = std::min(first_created, Seconds(tj.created_at()));
      last_created = std::max(last_created, Seconds(tj.created_at()));
    }
    const double tiles = std::max(1, r.tiles_size());
    // Submit cost: the spread of the tiles' creation times per tile.
    protocol += (last_created - first_created);
    const double wall = Seconds(j.finished_at()) - Seconds(j.started_at());
    const double fan_in = wall - Stage(r, "tiles");
    if (base_tile_s.empty()) {
      for (const auto& t : r.tiles()) base_tile_s.push_back(t.seconds());
      base_fan_in = fan_in;
    }
    std::map<std::string, double> projected;  // replica -> s at base times
    for (const auto& t : r.tiles()) {
      projected[Replica(t.worker())] +=
          static_cast<size_t>(t.tile()) < base_tile_s.size()
              ? base_tile_s[static_cast<size_t>(t.tile())]
              : t.seconds();
    }
    double max_projected = 0;
    for (const auto& [rep, sec] : projected)
      max_projected = std::max(max_projected, sec);
    std::string others;
    for (const auto& [rep, b] : busy) {
      if (rep == parent_replica) continue;
      char buf[64];
      std::snprintf(buf, sizeof buf, "%s%.1f (%d)", others.empty() ? "" : ", ",
                    b.first, b.second);
      others += buf;
    }
    const auto pb = busy.count(parent_replica) ? busy[parent_replica]
                                               : std::make_pair(0.0, 0);
    std::string rois;
    c.Artifact(j.id(), "rois.json", &rois);
    std::printf(
        "| %d | %d | %.1f | %.1f (%d tiles) | %s | %.1f | %.0f | %.0f | %.2f "
        "| %s | %.0f (%+.2f %%) |\n",
        n, r.tile_count(), wall, pb.first, pb.second,
        others.empty() ? "-" : others.c_str(), fan_in, 1000 * setup / tiles,
        1000 * protocol / tiles, serial_s / (max_projected + base_fan_in),
        rois == serial_rois ? "yes" : "NO", r.flight_length_m(),
        100 * (r.flight_length_m() / sr.flight_length_m() - 1));
    std::fflush(stdout);
  }
  for (auto& dm : daemons) dm->Terminate();
  return 0;
}
