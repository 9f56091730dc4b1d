#pragma once

// N real vantaged replicas on one store and one --data-dir (the shared
// volume), for the fault suite (replicas_test.cc). Each replica has its own
// port file and logs (<dir>/r<i>.port, r<i>.log.<start>); all get the same
// store arguments (SQLite: none, the data dir's vantage.db; PostgreSQL:
// --store URL) plus their own extras.
//
// Thread safety: none; drive it from the test's main thread (clients made
// from Channel() may be used from any thread).

#include <signal.h>

#include <chrono>
#include <memory>
#include <set>
#include <string>
#include <thread>
#include <vector>

#include "tests/integration/client.h"
#include "tests/integration/daemon.h"

namespace vantage::testing {

class Replicas {
 public:
  // `dir`: where the shared data dir (<dir>/data) and the per-replica files
  // go. `common`: arguments every replica gets.
  Replicas(std::string dir, std::vector<std::string> common)
      : dir_(std::move(dir)), common_(std::move(common)) {}

  // Adds (does not start) replica size().
  Daemon& Add(const std::vector<std::string>& extra = {}) {
    std::vector<std::string> args = common_;
    args.insert(args.end(), extra.begin(), extra.end());
    daemons_.push_back(std::make_unique<Daemon>(
        data_dir(), args, dir_ + "/r" + std::to_string(daemons_.size())));
    return *daemons_.back();
  }
  // Starts every replica in turn (each waits for the previous to serve).
  bool StartAll() {
    for (auto& d : daemons_) {
      if (!d->Start()) return false;
    }
    return true;
  }

  Daemon& operator[](size_t i) { return *daemons_[i]; }
  size_t size() const { return daemons_.size(); }
  std::string data_dir() const { return dir_ + "/data"; }

  // Every replica's current log, for a failing test's output.
  std::string Logs() const {
    std::string out;
    for (size_t i = 0; i < daemons_.size(); ++i) {
      out += "--- replica " + std::to_string(i) + " ---\n" + daemons_[i]->Log();
    }
    return out;
  }

 private:
  std::string dir_;
  std::vector<std::string> common_;
  std::vector<std::unique_ptr<Daemon>> daemons_;
};

// Uploads a waypoints scene of `n` random points; "" on failure. In the
// LOCAL CRS a route job needs no PROJ set-up: the cheapest real job.
inline std::string UploadWaypoints(Client& c, int n, uint64_t seed,
                                   const std::string& crs = "EPSG:28992") {
  v1::Scene scene;
  const auto st = c.Upload(RandomWaypointsCsv(n, seed),
                           v1::SCENE_KIND_WAYPOINTS, crs, "w.csv", &scene);
  return st.ok() ? scene.id() : "";
}

// A route job that keeps running for `seconds` (time budget, no iteration
// limit): long enough to kill or stop its replica mid-job.
inline v1::RouteParams LongRoute(double seconds, uint64_t seed = 11) {
  v1::RouteParams p;
  p.set_time_budget_s(seconds);
  p.set_max_iterations(1'000'000'000);
  p.set_seed(seed);
  return p;
}

// Every event of a job that has ended (the stream closes after the last).
inline std::vector<v1::JobEvent> AllEvents(Client& c, const std::string& id) {
  std::vector<v1::JobEvent> events;
  c.Watch(id, 0, &events, SIZE_MAX, std::chrono::seconds(30));
  return events;
}

// The state events of `events` that are `state`, in order.
inline std::vector<v1::StateChange> StatesOf(
    const std::vector<v1::JobEvent>& events, v1::JobState state) {
  std::vector<v1::StateChange> out;
  for (const auto& e : events) {
    if (e.has_state() && e.state().state() == state) out.push_back(e.state());
  }
  return out;
}

// The worker named by a RUNNING event ("started by host:pid:rand/wN"), and
// its process part (host:pid:rand) identifying the replica.
inline std::string StartedBy(const v1::StateChange& running) {
  const std::string prefix = "started by ";
  const std::string& m = running.message();
  return m.rfind(prefix, 0) == 0 ? m.substr(prefix.size()) : "";
}
inline std::string ProcessOf(const std::string& worker) {
  return worker.substr(0, worker.rfind('/'));
}

// Polls GetJob on `c` until `pred` or `timeout`.
template <typename Pred>
bool WaitJob(Client& c, const std::string& id, Pred pred,
             std::chrono::milliseconds timeout, v1::Job* job) {
  return c.WaitFor(id, pred, timeout, job);
}

inline bool Ended(const v1::Job& j) {
  return j.state() >= v1::JOB_STATE_SUCCEEDED;
}

}  // namespace vantage::testing
