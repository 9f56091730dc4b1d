#pragma once

// Thin gRPC helpers for integration tests.

#include <grpcpp/grpcpp.h>
#include <openssl/evp.h>

#include <chrono>
#include <fstream>
#include <random>
#include <string>
#include <thread>
#include <vector>

#include "google/rpc/error_details.pb.h"
#include "google/rpc/status.pb.h"
#include "vantage/v1/job.grpc.pb.h"
#include "vantage/v1/mission.grpc.pb.h"
#include "vantage/v1/scene.grpc.pb.h"
#include "vantage/v1/server.grpc.pb.h"

namespace vantage::testing {

namespace v1 = ::vantage::v1;

// SHA-256 of `data`, lowercase hex.
inline std::string Sha256Hex(const std::string& data) {
  unsigned char md[EVP_MAX_MD_SIZE];
  unsigned int n = 0;
  EVP_Digest(data.data(), data.size(), md, &n, EVP_sha256(), nullptr);
  static const char* hex = "0123456789abcdef";
  std::string out;
  for (unsigned int i = 0; i < n; ++i) {
    out += hex[md[i] >> 4];
    out += hex[md[i] & 15];
  }
  return out;
}

// The google.rpc details of a failed call.
struct ErrorDetails {
  std::string reason;
  std::vector<std::pair<std::string, std::string>> field_violations;
};
inline ErrorDetails DetailsOf(const grpc::Status& s) {
  ErrorDetails out;
  google::rpc::Status st;
  if (!st.ParseFromString(s.error_details())) return out;
  for (const auto& any : st.details()) {
    google::rpc::ErrorInfo info;
    google::rpc::BadRequest bad;
    if (any.UnpackTo(&info)) out.reason = info.reason();
    if (any.UnpackTo(&bad)) {
      for (const auto& v : bad.field_violations())
        out.field_violations.emplace_back(v.field(), v.description());
    }
  }
  return out;
}

// How Upload ends the stream: the protocol's finish message, or one of the
// ways a broken or hostile client ends it.
enum class UploadEnd {
  kFinish,
  kNoFinish,
  kWrongSha,
  kWrongSize,
  kCancelMidway
};

class Client {
 public:
  explicit Client(std::shared_ptr<grpc::Channel> channel)
      : scenes_(v1::SceneService::NewStub(channel)),
        jobs_(v1::JobService::NewStub(channel)),
        missions_(v1::MissionService::NewStub(channel)),
        server_(v1::ServerService::NewStub(channel)) {}

  // Uploads `data` in chunks of `chunk` bytes, then the finish message.
  grpc::Status Upload(const std::string& data, v1::SceneKind kind,
                      const std::string& crs, const std::string& name,
                      v1::Scene* out, size_t chunk = 64 * 1024,
                      const std::string& format = "",
                      UploadEnd end = UploadEnd::kFinish,
                      const std::string& idempotency_key = "") {
    grpc::ClientContext ctx;
    ctx.set_deadline(std::chrono::system_clock::now() +
                     std::chrono::seconds(120));
    auto w = scenes_->UploadScene(&ctx, out);
    v1::UploadSceneRequest md;
    md.mutable_metadata()->set_kind(kind);
    md.mutable_metadata()->set_crs(crs);
    md.mutable_metadata()->set_name(name);
    md.mutable_metadata()->set_format(format);
    md.mutable_metadata()->set_idempotency_key(idempotency_key);
    bool ok = w->Write(md);
    for (size_t off = 0; ok && off < data.size(); off += chunk) {
      if (end == UploadEnd::kCancelMidway && off >= data.size() / 2) {
        ctx.TryCancel();  // what a killed client looks like to the server
        return w->Finish();
      }
      v1::UploadSceneRequest c;
      c.mutable_chunk()->set_offset(static_cast<int64_t>(off));
      c.mutable_chunk()->set_data(data.substr(off, chunk));
      ok = w->Write(c);
    }
    if (ok && end != UploadEnd::kNoFinish) {
      v1::UploadSceneRequest f;
      f.mutable_finish()->set_total_bytes(
          static_cast<int64_t>(data.size()) +
          (end == UploadEnd::kWrongSize ? 1 : 0));
      f.mutable_finish()->set_sha256(end == UploadEnd::kWrongSha
                                         ? Sha256Hex(data + "x")
                                         : Sha256Hex(data));
      w->Write(f);
    }
    w->WritesDone();
    return w->Finish();
  }

  grpc::Status Submit(const v1::SubmitJobRequest& req,
                      v1::SubmitJobResponse* resp) {
    grpc::ClientContext ctx;
    return jobs_->SubmitJob(&ctx, req, resp);
  }

  std::string SubmitRoute(const std::string& scene_id,
                          const v1::RouteParams& params,
                          const std::string& key = "") {
    v1::SubmitJobRequest req;
    req.set_type(v1::JOB_TYPE_ROUTE);
    req.add_scene_ids(scene_id);
    *req.mutable_route() = params;
    req.set_idempotency_key(key);
    v1::SubmitJobResponse resp;
    const auto st = Submit(req, &resp);
    return st.ok() ? resp.job().id() : "";
  }

  grpc::Status GetJob(const std::string& id, v1::Job* out) {
    grpc::ClientContext ctx;
    v1::GetJobRequest req;
    req.set_job_id(id);
    return jobs_->GetJob(&ctx, req, out);
  }

  grpc::Status Delete(const std::string& id) {
    grpc::ClientContext ctx;
    v1::DeleteJobRequest req;
    req.set_job_id(id);
    v1::DeleteJobResponse resp;
    return jobs_->DeleteJob(&ctx, req, &resp);
  }

  grpc::Status ServerInfo(v1::ServerInfo* out) {
    grpc::ClientContext ctx;
    return server_->GetServerInfo(&ctx, v1::GetServerInfoRequest(), out);
  }

  grpc::Status Artifact(const std::string& job, const std::string& name,
                        std::string* data, std::string* media_type = nullptr) {
    grpc::ClientContext ctx;
    v1::GetJobArtifactRequest req;
    req.set_job_id(job);
    req.set_name(name);
    auto r = jobs_->GetJobArtifact(&ctx, req);
    v1::ArtifactChunk c;
    while (r->Read(&c)) {
      if (media_type && !c.media_type().empty()) *media_type = c.media_type();
      *data += c.data();
    }
    return r->Finish();
  }

  grpc::Status Cancel(const std::string& id, v1::Job* out) {
    grpc::ClientContext ctx;
    v1::CancelJobRequest req;
    req.set_job_id(id);
    return jobs_->CancelJob(&ctx, req, out);
  }

  // Reads the whole event stream (until the job's last event) or until
  // `max_events` events were read.
  grpc::Status Watch(const std::string& id, int64_t after_seq,
                     std::vector<v1::JobEvent>* out,
                     size_t max_events = SIZE_MAX,
                     std::chrono::seconds timeout = std::chrono::seconds(120)) {
    grpc::ClientContext ctx;
    ctx.set_deadline(std::chrono::system_clock::now() + timeout);
    v1::WatchJobRequest req;
    req.set_job_id(id);
    req.set_after_seq(after_seq);
    auto r = jobs_->WatchJob(&ctx, req);
    v1::JobEvent e;
    while (out->size() < max_events && r->Read(&e)) out->push_back(e);
    if (out->size() >= max_events) {
      ctx.TryCancel();
      r->Finish().ok();
      return grpc::Status::OK;
    }
    return r->Finish();
  }

  // Polls GetJob until `pred` holds or the timeout passes.
  template <typename Pred>
  bool WaitFor(const std::string& id, Pred pred,
               std::chrono::milliseconds timeout, v1::Job* job) {
    const auto deadline = std::chrono::steady_clock::now() + timeout;
    while (std::chrono::steady_clock::now() < deadline) {
      if (GetJob(id, job).ok() && pred(*job)) return true;
      std::this_thread::sleep_for(std::chrono::milliseconds(10));
    }
    return false;
  }

  grpc::Status GetMission(const std::string& job, int uav, v1::Mission* out) {
    grpc::ClientContext ctx;
    v1::GetMissionRequest req;
    req.set_job_id(job);
    req.set_uav_index(uav);
    return missions_->GetMission(&ctx, req, out);
  }

  grpc::Status Export(const std::string& job, v1::MissionFormat format,
                      std::string* data, std::string* filename = nullptr) {
    grpc::ClientContext ctx;
    v1::ExportMissionRequest req;
    req.set_job_id(job);
    req.set_format(format);
    auto r = missions_->ExportMission(&ctx, req);
    v1::ExportMissionChunk c;
    while (r->Read(&c)) {
      if (filename && !c.filename().empty()) *filename = c.filename();
      *data += c.data();
    }
    return r->Finish();
  }

  // Any export request; `first` gets the first chunk's metadata (data
  // cleared).
  grpc::Status Export(const v1::ExportMissionRequest& req, std::string* data,
                      v1::ExportMissionChunk* first) {
    grpc::ClientContext ctx;
    auto r = missions_->ExportMission(&ctx, req);
    v1::ExportMissionChunk c;
    bool got_first = false;
    while (r->Read(&c)) {
      if (!got_first && first != nullptr) {
        *first = c;
        first->clear_data();
      }
      got_first = true;
      *data += c.data();
    }
    return r->Finish();
  }

  v1::SceneService::Stub& scenes() { return *scenes_; }
  v1::JobService::Stub& jobs() { return *jobs_; }
  v1::MissionService::Stub& missions() { return *missions_; }

 private:
  std::unique_ptr<v1::SceneService::Stub> scenes_;
  std::unique_ptr<v1::JobService::Stub> jobs_;
  std::unique_ptr<v1::MissionService::Stub> missions_;
  std::unique_ptr<v1::ServerService::Stub> server_;
};

// CSV of n random waypoints in a 2 km square (EPSG:28992 around Delft).
inline std::string RandomWaypointsCsv(int n, uint64_t seed) {
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> u(0, 2000);
  std::string out = "x,y,z\n";
  for (int i = 0; i < n; ++i) {
    out += std::to_string(84000 + u(rng)) + "," +
           std::to_string(446500 + u(rng)) + "," +
           std::to_string(30 + u(rng) / 100) + "\n";
  }
  return out;
}

inline std::string ReadFile(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  return std::string((std::istreambuf_iterator<char>(in)),
                     std::istreambuf_iterator<char>());
}

}  // namespace vantage::testing
