// Load bench (issue 10, "Load"): one vantaged, 1,000 WatchJob streams held
// open, tiny route jobs submitted at a fixed rate for a fixed time.
// Reports p50/p99/max submit latency and vantaged's RSS and thread count
// (/proc/PID/status) before, while and after the streams are held, and
// fails (exit 1) if the daemon's threads grow with the streams (a thread
// per stream) or a stream or submit fails.
//
//   load_bench [--vantaged PATH | --target HOST:PORT [--pid PID]]
//              [--streams 1000] [--rate 20] [--seconds 60]
//              [--baseline-seconds 10]
//
// Client side: the gRPC callback API (one reactor object per stream, no
// thread per stream) over 8 channels, each its own HTTP/2 connection.
// The streams watch two long jobs (route, time budget = the run), so they
// stay open and carry those jobs' progress events; the tiny jobs (6
// waypoints) run on the other workers.

#include <fcntl.h>
#include <grpcpp/grpcpp.h>
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <condition_variable>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <memory>
#include <mutex>
#include <random>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include "grpc/health/v1/health.grpc.pb.h"
#include "tests/integration/client.h"
#include "vantage/v1/job.grpc.pb.h"
#include "vantage/v1/scene.grpc.pb.h"

namespace {

namespace v1 = ::vantage::v1;
using Clock = std::chrono::steady_clock;

struct Options {
  std::string vantaged;
  std::string target;
  pid_t pid = 0;
  int streams = 1000;
  double rate = 20;
  double seconds = 60;
  double baseline_seconds = 10;
};

struct ProcStatus {
  int64_t rss_kb = -1;
  int64_t threads = -1;
};

ProcStatus ReadStatus(pid_t pid) {
  ProcStatus out;
  std::ifstream in("/proc/" + std::to_string(pid) + "/status");
  std::string line;
  while (std::getline(in, line)) {
    if (line.rfind("VmRSS:", 0) == 0) out.rss_kb = std::atoll(line.c_str() + 6);
    if (line.rfind("Threads:", 0) == 0)
      out.threads = std::atoll(line.c_str() + 8);
  }
  return out;
}

// vantaged on a temp data dir and a port it picks (--port-file).
class OwnDaemon {
 public:
  bool Start(const std::string& binary, int streams) {
    char tmpl[] = "/tmp/vantage-load-XXXXXX";
    if (!::mkdtemp(tmpl)) return false;
    dir_ = tmpl;
    const std::string port_file = dir_ + "/port";
    const std::string limit = std::to_string(streams * 2 + 100);
    std::vector<std::string> args = {binary,
                                     "--listen",
                                     "127.0.0.1:0",
                                     "--data-dir",
                                     dir_ + "/data",
                                     "--port-file",
                                     port_file,
                                     "--log-level",
                                     "warn",
                                     "--workers",
                                     "4",
                                     "--max-watch-streams",
                                     limit,
                                     "--max-watch-streams-per-client",
                                     limit};
    pid_ = ::fork();
    if (pid_ == 0) {
      const int fd =
          ::open((dir_ + "/log").c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
      ::dup2(fd, 1);
      ::dup2(fd, 2);
      std::vector<char*> argv;
      for (auto& a : args) argv.push_back(a.data());
      argv.push_back(nullptr);
      ::execv(argv[0], argv.data());
      ::_exit(127);
    }
    const auto deadline = Clock::now() + std::chrono::seconds(30);
    while (Clock::now() < deadline) {
      int status = 0;
      if (::waitpid(pid_, &status, WNOHANG) == pid_) {
        pid_ = -1;
        return false;
      }
      std::ifstream pf(port_file);
      int port = 0;
      if (pf >> port && port > 0) {
        address_ = "127.0.0.1:" + std::to_string(port);
        return true;
      }
      std::this_thread::sleep_for(std::chrono::milliseconds(20));
    }
    return false;
  }
  ~OwnDaemon() {
    if (pid_ > 0) {
      ::kill(pid_, SIGTERM);
      int status = 0;
      ::waitpid(pid_, &status, 0);
    }
    if (!dir_.empty()) {
      std::error_code ec;
      std::filesystem::remove_all(dir_, ec);
    }
  }
  pid_t pid() const { return pid_; }
  const std::string& address() const { return address_; }
  std::string Log() const {
    std::ifstream in(dir_ + "/log");
    std::stringstream ss;
    ss << in.rdbuf();
    return ss.str();
  }

 private:
  std::string dir_;
  std::string address_;
  pid_t pid_ = -1;
};

struct StreamStats {
  std::mutex mu;
  std::condition_variable cv;
  int established = 0;  // got their first event
  int done = 0;
  int failed = 0;  // ended with an error other than CANCELLED
  int64_t events = 0;
  std::string first_error;
};

// One WatchJob stream: a reactor, driven by gRPC's callback threads.
class Watcher : public grpc::ClientReadReactor<v1::JobEvent> {
 public:
  Watcher(v1::JobService::Stub* stub, const std::string& job,
          StreamStats* stats)
      : stats_(stats) {
    req_.set_job_id(job);
    stub->async()->WatchJob(&ctx_, &req_, this);
    StartRead(&event_);
    StartCall();
  }
  void OnReadDone(bool ok) override {
    if (!ok) return;  // OnDone follows
    {
      std::lock_guard<std::mutex> lock(stats_->mu);
      ++stats_->events;
      if (!seen_) {
        seen_ = true;
        ++stats_->established;
        stats_->cv.notify_all();
      }
    }
    StartRead(&event_);
  }
  void OnDone(const grpc::Status& s) override {
    std::lock_guard<std::mutex> lock(stats_->mu);
    ++stats_->done;
    if (!s.ok() && s.error_code() != grpc::StatusCode::CANCELLED) {
      ++stats_->failed;
      if (stats_->first_error.empty())
        stats_->first_error =
            std::to_string(s.error_code()) + " " + s.error_message();
    }
    stats_->cv.notify_all();
  }
  void Cancel() { ctx_.TryCancel(); }

 private:
  StreamStats* stats_;
  grpc::ClientContext ctx_;
  v1::WatchJobRequest req_;
  v1::JobEvent event_;
  bool seen_ = false;
};

std::string WaypointsCsv(int n, uint64_t seed) {
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> u(0, 2000);
  std::string out = "x,y,z\n";
  for (int i = 0; i < n; ++i) {
    char line[96];
    std::snprintf(line, sizeof line, "%.3f,%.3f,%.3f\n", 84000 + u(rng),
                  446500 + u(rng), 30 + u(rng) / 100);
    out += line;
  }
  return out;
}

grpc::Status Upload(v1::SceneService::Stub* scenes, const std::string& csv,
                    const std::string& name, std::string* id) {
  grpc::ClientContext ctx;
  ctx.set_deadline(std::chrono::system_clock::now() + std::chrono::seconds(60));
  v1::Scene scene;
  auto w = scenes->UploadScene(&ctx, &scene);
  v1::UploadSceneRequest md;
  md.mutable_metadata()->set_kind(v1::SCENE_KIND_WAYPOINTS);
  md.mutable_metadata()->set_crs("EPSG:28992");
  md.mutable_metadata()->set_name(name);
  w->Write(md);
  v1::UploadSceneRequest c;
  c.mutable_chunk()->set_offset(0);
  c.mutable_chunk()->set_data(csv);
  w->Write(c);
  v1::UploadSceneRequest f;
  f.mutable_finish()->set_total_bytes(static_cast<int64_t>(csv.size()));
  f.mutable_finish()->set_sha256(vantage::testing::Sha256Hex(csv));
  w->Write(f);
  w->WritesDone();
  const grpc::Status s = w->Finish();
  *id = scene.id();
  return s;
}

double Percentile(std::vector<double> v, double p) {
  if (v.empty()) return 0;
  std::sort(v.begin(), v.end());
  const size_t i =
      std::min(v.size() - 1,
               static_cast<size_t>(p / 100.0 * static_cast<double>(v.size())));
  return v[i];
}

void PrintStatus(const char* when, pid_t pid, const ProcStatus& s) {
  if (pid <= 0) {
    std::printf("  %-34s (no --pid: RSS and threads not read)\n", when);
    return;
  }
  std::printf("  %-34s RSS %7.1f MiB  threads %4lld\n", when,
              static_cast<double>(s.rss_kb) / 1024.0,
              static_cast<long long>(s.threads));
}

struct SubmitStats {
  std::vector<double> latency_ms;
  std::vector<std::string> ids;
  int total = 0, errors = 0, late = 0;
  std::string first_error;
  double run_s = 0;
};

// Submits tiny route jobs at `rate` for `seconds`, open loop: each is sent
// at its scheduled time through the callback API, whether or not earlier
// ones have been answered, so a slow answer shows as latency, not as a
// lower rate. Samples /proc/PID/status into *peak once a second.
SubmitStats SubmitPhase(
    const std::vector<std::unique_ptr<v1::JobService::Stub>>& jobs,
    const std::string& tiny_scene, double rate, double seconds, pid_t pid,
    ProcStatus* peak) {
  struct Pending {
    grpc::ClientContext ctx;
    v1::SubmitJobRequest req;
    v1::SubmitJobResponse resp;
    Clock::time_point sent;
  };
  std::mutex mu;
  std::condition_variable cv;
  SubmitStats out;
  int answered = 0;
  out.total = static_cast<int>(rate * seconds);
  const auto t0 = Clock::now();
  auto next_sample = t0;
  for (int i = 0; i < out.total; ++i) {
    const auto at = t0 + std::chrono::duration_cast<Clock::duration>(
                             std::chrono::duration<double>(i / rate));
    std::this_thread::sleep_until(at);
    if (Clock::now() > at + std::chrono::milliseconds(10)) ++out.late;
    auto* p = new Pending;
    p->req.set_type(v1::JOB_TYPE_ROUTE);
    p->req.add_scene_ids(tiny_scene);
    p->req.mutable_route()->set_max_iterations(10);
    p->req.mutable_route()->set_seed(static_cast<uint64_t>(i) + 10);
    p->ctx.set_deadline(std::chrono::system_clock::now() +
                        std::chrono::seconds(30));
    p->sent = Clock::now();
    jobs[static_cast<size_t>(i) % jobs.size()]->async()->SubmitJob(
        &p->ctx, &p->req, &p->resp, [&, p](grpc::Status st) {
          const double ms =
              std::chrono::duration<double, std::milli>(Clock::now() - p->sent)
                  .count();
          std::lock_guard<std::mutex> lock(mu);
          out.latency_ms.push_back(ms);
          if (st.ok()) {
            out.ids.push_back(p->resp.job().id());
          } else {
            ++out.errors;
            if (out.first_error.empty()) out.first_error = st.error_message();
          }
          ++answered;
          delete p;
          cv.notify_all();
        });
    if (pid > 0 && Clock::now() >= next_sample) {
      const ProcStatus now = ReadStatus(pid);
      peak->rss_kb = std::max(peak->rss_kb, now.rss_kb);
      peak->threads = std::max(peak->threads, now.threads);
      next_sample += std::chrono::seconds(1);
    }
  }
  std::unique_lock<std::mutex> lock(mu);
  cv.wait(lock, [&] { return answered >= out.total; });
  out.run_s = std::chrono::duration<double>(Clock::now() - t0).count();
  return out;
}

void PrintSubmits(const char* what, const SubmitStats& s) {
  std::printf(
      "  %s: %d submits in %.1f s (%d sent > 10 ms late, %d "
      "errors%s%s); latency p50 %.2f ms, p99 %.2f ms, max %.2f ms\n",
      what, s.total, s.run_s, s.late, s.errors,
      s.first_error.empty() ? "" : ": ", s.first_error.c_str(),
      Percentile(s.latency_ms, 50), Percentile(s.latency_ms, 99),
      Percentile(s.latency_ms, 100));
}

int Run(const Options& o) {
  OwnDaemon own;
  std::string address = o.target;
  pid_t pid = o.pid;
  if (address.empty()) {
    if (!own.Start(o.vantaged, o.streams)) {
      std::fprintf(stderr, "load_bench: cannot start %s\n%s\n",
                   o.vantaged.c_str(), own.Log().c_str());
      return 2;
    }
    address = own.address();
    pid = own.pid();
  }
  constexpr int kChannels = 8;
  std::vector<std::shared_ptr<grpc::Channel>> channels;
  for (int i = 0; i < kChannels; ++i) {
    grpc::ChannelArguments args;
    // A connection per channel: streams spread over 8 HTTP/2 connections.
    args.SetInt(GRPC_ARG_USE_LOCAL_SUBCHANNEL_POOL, 1);
    args.SetInt("vantage.load_bench.channel", i);
    channels.push_back(grpc::CreateCustomChannel(
        address, grpc::InsecureChannelCredentials(), args));
  }
  {
    auto health = grpc::health::v1::Health::NewStub(channels[0]);
    const auto deadline = Clock::now() + std::chrono::seconds(30);
    bool up = false;
    while (!up && Clock::now() < deadline) {
      grpc::ClientContext ctx;
      ctx.set_deadline(std::chrono::system_clock::now() +
                       std::chrono::seconds(2));
      grpc::health::v1::HealthCheckResponse resp;
      up = health->Check(&ctx, {}, &resp).ok() &&
           resp.status() == grpc::health::v1::HealthCheckResponse::SERVING;
      if (!up) std::this_thread::sleep_for(std::chrono::milliseconds(100));
    }
    if (!up) {
      std::fprintf(stderr, "load_bench: %s is not serving\n", address.c_str());
      return 2;
    }
  }
  std::vector<std::unique_ptr<v1::JobService::Stub>> jobs;
  for (auto& c : channels) jobs.push_back(v1::JobService::NewStub(c));
  auto scenes = v1::SceneService::NewStub(channels[0]);

  std::string tiny_scene, long_scene;
  grpc::Status s =
      Upload(scenes.get(), WaypointsCsv(6, 1), "tiny.csv", &tiny_scene);
  if (s.ok())
    s = Upload(scenes.get(), WaypointsCsv(300, 2), "long.csv", &long_scene);
  if (!s.ok()) {
    std::fprintf(stderr, "load_bench: upload: %s\n", s.error_message().c_str());
    return 2;
  }
  // One long job the streams watch: it runs (one core) for the whole bench
  // and sends its progress events to every stream.
  std::vector<std::string> long_jobs;
  for (int i = 0; i < 1; ++i) {
    v1::SubmitJobRequest req;
    req.set_type(v1::JOB_TYPE_ROUTE);
    req.add_scene_ids(long_scene);
    req.mutable_route()->set_time_budget_s(std::min(3600.0, o.seconds + 120));
    req.mutable_route()->set_seed(static_cast<uint64_t>(i) + 1);
    v1::SubmitJobResponse resp;
    grpc::ClientContext ctx;
    s = jobs[0]->SubmitJob(&ctx, req, &resp);
    if (!s.ok()) {
      std::fprintf(stderr, "load_bench: submit: %s\n",
                   s.error_message().c_str());
      return 2;
    }
    long_jobs.push_back(resp.job().id());
  }
  std::this_thread::sleep_for(std::chrono::seconds(1));
  const ProcStatus before = ReadStatus(pid);
  // The same submits without streams (the long job already running), to
  // tell what the streams cost from what the machine's load costs.
  ProcStatus base_peak = before;
  const SubmitStats base = SubmitPhase(jobs, tiny_scene, o.rate,
                                       o.baseline_seconds, pid, &base_peak);

  StreamStats stats;
  std::vector<std::unique_ptr<Watcher>> watchers;
  const auto t_open = Clock::now();
  for (int i = 0; i < o.streams; ++i) {
    watchers.push_back(std::make_unique<Watcher>(
        jobs[static_cast<size_t>(i % kChannels)].get(),
        long_jobs[static_cast<size_t>(i) % long_jobs.size()], &stats));
  }
  {
    std::unique_lock<std::mutex> lock(stats.mu);
    stats.cv.wait_for(lock, std::chrono::seconds(60), [&] {
      return stats.established + stats.done >= o.streams;
    });
  }
  const double open_s =
      std::chrono::duration<double>(Clock::now() - t_open).count();
  int established = 0;
  {
    std::lock_guard<std::mutex> lock(stats.mu);
    established = stats.established;
  }
  const ProcStatus held = ReadStatus(pid);

  ProcStatus peak = held;
  const SubmitStats run =
      SubmitPhase(jobs, tiny_scene, o.rate, o.seconds, pid, &peak);
  int open_at_end = 0;
  int64_t events = 0;
  {
    std::lock_guard<std::mutex> lock(stats.mu);
    open_at_end = o.streams - stats.done;
    events = stats.events;
  }

  // The tiny jobs' outcome (they ran on the other workers meanwhile).
  int succeeded = 0, unfinished = 0;
  for (const auto& id : run.ids) {
    v1::GetJobRequest req;
    req.set_job_id(id);
    v1::Job job;
    grpc::ClientContext ctx;
    if (jobs[0]->GetJob(&ctx, req, &job).ok()) {
      succeeded += job.state() == v1::JOB_STATE_SUCCEEDED;
      unfinished += job.state() == v1::JOB_STATE_QUEUED ||
                    job.state() == v1::JOB_STATE_RUNNING;
    }
  }
  // Close the streams from the client side (the cancelled long job would
  // end them only at its next heartbeat, up to --lease-seconds / 3 later),
  // then cancel the long job.
  for (auto& w : watchers) w->Cancel();
  {
    std::unique_lock<std::mutex> lock(stats.mu);
    stats.cv.wait_for(lock, std::chrono::seconds(30),
                      [&] { return stats.done >= o.streams; });
  }
  for (const auto& id : long_jobs) {
    v1::CancelJobRequest req;
    req.set_job_id(id);
    v1::Job job;
    grpc::ClientContext ctx;
    jobs[0]->CancelJob(&ctx, req, &job).ok();
  }
  std::this_thread::sleep_for(std::chrono::seconds(2));
  const ProcStatus after = ReadStatus(pid);

  std::printf(
      "load_bench: vantaged %s, %d WatchJob streams over %d "
      "connections, %.0f submits/s for %.0f s\n",
      address.c_str(), o.streams, kChannels, o.rate, o.seconds);
  std::printf(
      "  streams: %d/%d established in %.2f s, %d open at the end of "
      "the run, %lld events received, %d failed%s%s\n",
      established, o.streams, open_s, open_at_end,
      static_cast<long long>(events), stats.failed,
      stats.first_error.empty() ? "" : ": ", stats.first_error.c_str());
  PrintSubmits("baseline, no streams", base);
  PrintSubmits("with the streams held", run);
  std::printf(
      "  tiny jobs: %d succeeded, %d still queued/running at the "
      "end\n",
      succeeded, unfinished);
  PrintStatus("before the streams:", pid, before);
  PrintStatus("streams held, before submits:", pid, held);
  PrintStatus("peak while submitting:", pid, peak);
  PrintStatus("after the streams closed:", pid, after);

  bool ok = established == o.streams && stats.failed == 0 && run.errors == 0 &&
            base.errors == 0 && open_at_end == o.streams;
  if (pid > 0) {
    // A thread per stream would add ~o.streams threads; gRPC's callback
    // server adds a few pollers at most.
    const int64_t grown = std::max(held.threads, peak.threads) - before.threads;
    const bool per_stream = grown >= std::max<int64_t>(o.streams / 10, 32);
    std::printf("  threads per stream: %+lld threads for %d streams: %s\n",
                static_cast<long long>(grown), o.streams,
                per_stream ? "FAIL (grows with the streams)"
                           : "ok (no thread per stream)");
    ok = ok && !per_stream;
  }
  std::printf("load_bench: %s\n", ok ? "ok" : "FAILED");
  return ok ? 0 : 1;
}

}  // namespace

int main(int argc, char** argv) {
  Options o;
#ifdef VANTAGED_PATH
  o.vantaged = VANTAGED_PATH;
#endif
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    auto value = [&]() -> std::string {
      if (i + 1 >= argc) {
        std::fprintf(stderr, "load_bench: %s needs a value\n", a.c_str());
        std::exit(2);
      }
      return argv[++i];
    };
    if (a == "--vantaged") {
      o.vantaged = value();
    } else if (a == "--target") {
      o.target = value();
    } else if (a == "--pid") {
      o.pid = static_cast<pid_t>(std::atoi(value().c_str()));
    } else if (a == "--streams") {
      o.streams = std::atoi(value().c_str());
    } else if (a == "--rate") {
      o.rate = std::atof(value().c_str());
    } else if (a == "--seconds") {
      o.seconds = std::atof(value().c_str());
    } else if (a == "--baseline-seconds") {
      o.baseline_seconds = std::atof(value().c_str());
    } else {
      std::fprintf(stderr,
                   "usage: load_bench [--vantaged PATH | --target HOST:PORT "
                   "[--pid PID]] [--streams N] [--rate PER_S] [--seconds S] "
                   "[--baseline-seconds S]\n");
      return 2;
    }
  }
  if (o.streams < 1 || o.rate <= 0 || o.seconds <= 0 ||
      o.baseline_seconds <= 0) {
    std::fprintf(stderr, "load_bench: --streams, --rate, --seconds > 0\n");
    return 2;
  }
  return Run(o);
}
