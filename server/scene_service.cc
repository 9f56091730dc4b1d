#include "server/scene_service.h"

#include <spdlog/spdlog.h>
#include <sys/statvfs.h>

#include <nlohmann/json.hpp>

#include "core/common/params.h"
#include "core/common/status_macros.h"
#include "core/common/status_reason.h"
#include "core/common/strings.h"
#include "core/geo/crs_transformer.h"
#include "server/auth/call_peer.h"
#include "server/convert.h"
#include "server/reactors.h"
#include "server/request_checks.h"
#include "server/scene_ingest.h"
#include "storage/ids.h"

namespace vantage::server {

namespace {

std::string CanonicalCrs(const std::string& crs) {
  return geo::IsLocalCrs(crs) ? std::string("LOCAL") : ToUpper(crs);
}

// Free bytes on the file system of `dir`; -1 if unknown.
int64_t FreeDiskBytes(const std::string& dir) {
  struct statvfs st {};
  if (::statvfs(dir.c_str(), &st) != 0) return -1;
  return static_cast<int64_t>(st.f_bavail) * static_cast<int64_t>(st.f_frsize);
}

}  // namespace

// One upload: metadata, then chunks streamed straight into a blob file,
// then a finish message whose size and SHA-256 must match before anything
// is stored; validation runs on the ingest executor. A stream that ends
// any other way (client killed, cancelled, idle too long) stores nothing.
//
// Threads: gRPC callbacks, the service's idle watchdog and the ingest
// executor all touch the reactor; `mu_` guards its state, and `finished_`
// makes Finish happen exactly once.
class UploadReactor final
    : public grpc::ServerReadReactor<v1::UploadSceneRequest> {
 public:
  UploadReactor(SceneService* service, grpc::CallbackServerContext* ctx,
                v1::Scene* response)
      : service_(service),
        deps_(service->deps_),
        ctx_(ctx),
        peer_(auth::CallPeer(ctx)),
        response_(response) {
    last_activity_ms_ = deps_.clock();
    auto who = deps_.gate->Authorize(ctx);
    if (!who.ok()) {
      std::lock_guard<std::mutex> lock(mu_);
      FinishLocked(who.status());
      return;
    }
    principal_ = who->principal;
    if (absl::Status s = service_->Register(this, principal_); !s.ok()) {
      std::lock_guard<std::mutex> lock(mu_);
      FinishLocked(s);
      return;
    }
    registered_ = true;
    StartRead(&request_);
  }

  void OnReadDone(bool ok) override {
    std::lock_guard<std::mutex> lock(mu_);
    if (finished_) return;
    last_activity_ms_ = deps_.clock();
    if (!ok) {
      // The client half-closed, or the stream broke (killed client,
      // cancel): only a half-close after `finish` is a complete upload.
      if (cancelled_) {
        FinishLocked(absl::CancelledError(
            "upload cancelled by the client; nothing stored"));
      } else if (!finish_seen_) {
        FinishLocked(
            WithReason(absl::InvalidArgumentError(StrCat(
                           "upload ended after ", writer_ ? writer_->size() : 0,
                           " bytes without a finish message (total_bytes, "
                           "sha256); nothing stored")),
                       "UPLOAD_INCOMPLETE"));
      } else {
        Complete();
      }
      return;
    }
    if (absl::Status s = Handle(); !s.ok()) {
      FinishLocked(s);
      return;
    }
    StartRead(&request_);
  }

  void OnCancel() override {
    std::lock_guard<std::mutex> lock(mu_);
    cancelled_ = true;
    // A pending read completes with ok = false; drop the partial file now.
    if (!validating_) writer_.reset();
  }

  void OnDone() override {
    if (registered_) {
      ReleaseSlotLocked();  // no other thread touches the reactor any more
      service_->Unregister(this);
    }
    delete this;
  }

  // Called by the watchdog: finishes an upload idle for longer than the
  // limit (a pending read then completes with ok = false).
  void CheckIdle(int64_t now_ms) {
    std::lock_guard<std::mutex> lock(mu_);
    if (finished_ || validating_) return;
    if (now_ms - last_activity_ms_ > deps_.upload_idle_timeout_ms) {
      FinishLocked(WithReason(
          absl::DeadlineExceededError(
              StrCat("upload idle for more than ",
                     static_cast<double>(deps_.upload_idle_timeout_ms) / 1000,
                     " s; nothing stored")),
          "UPLOAD_IDLE"));
    }
  }

 private:
  absl::Status Handle() {
    if (request_.has_metadata()) {
      if (writer_ || finish_seen_)
        return absl::InvalidArgumentError("metadata sent twice");
      metadata_ = request_.metadata();
      auto kind = SceneKindFromProto(metadata_.kind());
      if (!kind.ok())
        return params::FieldError("metadata.kind",
                                  std::string(kind.status().message()));
      kind_ = *kind;
      RETURN_IF_ERROR(ValidateSceneMetadata(metadata_));
      if (!metadata_.idempotency_key().empty()) {
        ASSIGN_OR_RETURN(auto existing, deps_.store->FindSceneByIdempotencyKey(
                                            metadata_.idempotency_key()));
        // A retry of a stored upload: read it to its finish message and
        // answer with the stored scene if it is the same upload, refuse it
        // if the key was used for something else.
        if (existing) {
          if (existing->kind != kind_ ||
              existing->crs != CanonicalCrs(metadata_.crs())) {
            return KeyReused(*existing, "kind or CRS");
          }
          existing_ = std::move(*existing);
        }
      }
      RETURN_IF_ERROR(CheckDisk(0));
      if (deps_.quotas.stored_bytes > 0 && !existing_) {
        ASSIGN_OR_RETURN(stored_before_, service_->StoredBytesOf(principal_));
        RETURN_IF_ERROR(CheckStoredQuota(0));
      }
      ASSIGN_OR_RETURN(writer_, deps_.blobs->NewWriter());
      return absl::OkStatus();
    }
    if (request_.has_chunk()) {
      if (!writer_)
        return absl::InvalidArgumentError(
            "the first message must carry metadata");
      if (finish_seen_)
        return absl::InvalidArgumentError("chunk after the finish message");
      const auto& c = request_.chunk();
      if (c.offset() != writer_->size()) {
        return absl::InvalidArgumentError(StrCat(
            "chunk at offset ", c.offset(), " out of order: ", writer_->size(),
            " bytes received so far"));
      }
      const auto n = static_cast<int64_t>(c.data().size());
      if (n > kMaxChunkBytes) {
        return absl::ResourceExhaustedError(StrCat(
            "chunk of ", n, " bytes exceeds the limit of ", kMaxChunkBytes));
      }
      if (writer_->size() + n > deps_.max_upload_bytes) {
        return absl::ResourceExhaustedError(
            StrCat("scene exceeds the upload limit of ",
                   deps_.max_upload_bytes >> 20, " MiB"));
      }
      if (!existing_) RETURN_IF_ERROR(CheckStoredQuota(writer_->size() + n));
      // statvfs every 16 MiB, not every chunk.
      if (writer_->size() / (16 << 20) != (writer_->size() + n) / (16 << 20))
        RETURN_IF_ERROR(CheckDisk(16 << 20));
      return writer_->Append(c.data());
    }
    if (request_.has_finish()) {
      if (!writer_)
        return absl::InvalidArgumentError(
            "the first message must carry metadata");
      if (finish_seen_) return absl::InvalidArgumentError("finish sent twice");
      finish_ = request_.finish();
      finish_seen_ = true;
      return absl::OkStatus();
    }
    return absl::InvalidArgumentError("empty upload message");
  }

  absl::Status CheckDisk(int64_t more) {
    const int64_t free = FreeDiskBytes(deps_.data_dir);
    if (free >= 0 && free - more < deps_.min_free_disk_bytes) {
      return WithReason(
          absl::ResourceExhaustedError(
              StrCat("the data dir has ", free >> 20, " MiB free, less than ",
                     deps_.min_free_disk_bytes >> 20,
                     " MiB the server keeps; upload refused")),
          "DISK_FULL");
    }
    return absl::OkStatus();
  }

  // RESOURCE_EXHAUSTED when the principal's scenes and `more` bytes of
  // this upload exceed --quota-stored-mb.
  absl::Status CheckStoredQuota(int64_t more) const {
    const int64_t limit = deps_.quotas.stored_bytes;
    // Before the first byte (more == 0) a principal already at its limit
    // is refused; after, what it stores plus this upload must fit.
    const bool fits =
        more == 0 ? stored_before_ < limit : stored_before_ + more <= limit;
    if (limit <= 0 || fits) return absl::OkStatus();
    return WithReason(absl::ResourceExhaustedError(StrCat(
                          "principal ", EscapeForLog(principal_), " stores ",
                          stored_before_, " bytes of scenes",
                          more > 0 ? StrCat(" and this upload ", more) : "",
                          "; the per-principal limit --quota-stored-mb is ",
                          limit >> 20, " MiB (", limit, " bytes)")),
                      "QUOTA_STORED_BYTES");
  }

  absl::Status KeyReused(const storage::SceneRecord& first,
                         std::string_view what) {
    return WithReason(
        absl::AlreadyExistsError(StrCat("idempotency key '",
                                        EscapeForLog(first.idempotency_key),
                                        "' was already used for scene ",
                                        first.id, " with a different ", what)),
        "IDEMPOTENCY_KEY_REUSED");
  }

  // mu_ held. Checks size and checksum, then hands validation to the
  // ingest executor.
  void Complete() {
    if (existing_) {
      // The same bytes as the stored scene (size and the client's SHA-256):
      // the first upload's answer was lost; do not store it twice.
      if (existing_->size_bytes == finish_.total_bytes() &&
          existing_->sha256 == ToLower(finish_.sha256())) {
        spdlog::info("upload from {}: idempotent retry of scene {}", peer_,
                     existing_->id);
        ToProto(*existing_, response_);
        FinishLocked(absl::OkStatus());
      } else {
        FinishLocked(KeyReused(*existing_, "payload"));
      }
      return;
    }
    if (writer_->size() == 0) {
      FinishLocked(
          absl::InvalidArgumentError("empty scene: no bytes uploaded"));
      return;
    }
    if (finish_.total_bytes() != writer_->size()) {
      FinishLocked(
          WithReason(absl::InvalidArgumentError(StrCat(
                         "finish says ", finish_.total_bytes(), " bytes, ",
                         writer_->size(), " arrived; nothing stored")),
                     "UPLOAD_INCOMPLETE"));
      return;
    }
    std::string format = ToLower(metadata_.format());
    if (format.empty()) {
      auto inferred =
          InferFormat(kind_, FileNameOf(metadata_), writer_->temp_path());
      if (!inferred.ok()) {
        FinishLocked(inferred.status());
        return;
      }
      format = *inferred;
    }
    validating_ = true;
    const absl::Status queued =
        service_->ingest_->Submit(EstimateIngestBytes(format, writer_->size()),
                                  [this, format] { Validate(format); });
    if (!queued.ok()) {
      validating_ = false;
      FinishLocked(queued);
    }
  }

  // On the ingest executor.
  void Validate(const std::string& format) {
    // The readers return Status and never throw (core/io), but whatever a
    // library throws must end this RPC, not leave it open forever.
    absl::Status s;
    try {
      s = ValidateAndStore(format);
    } catch (const std::bad_alloc&) {
      s = absl::ResourceExhaustedError(
          "not enough memory to validate this scene");
    } catch (const std::exception& e) {
      s = absl::InternalError(StrCat("validation failed: ", e.what()));
    } catch (...) {
      s = absl::InternalError(
          "validation failed with a non-standard exception");
    }
    // Finish() must be the last touch of this reactor: once it is called
    // with no operation pending, gRPC may run OnDone and delete it on
    // another thread, so the lock is released first.
    grpc::Status status;
    {
      std::lock_guard<std::mutex> lock(mu_);
      validating_ = false;
      if (finished_) return;
      finished_ = true;
      if (!s.ok())
        spdlog::info("upload from {} rejected: {}", peer_,
                     EscapeForLog(s.ToString()));
      writer_.reset();
      status = ToGrpc(s);
      ReleaseSlotLocked();
    }
    Finish(status);
  }

  absl::Status ValidateAndStore(const std::string& format) {
    return [&]() -> absl::Status {
      ASSIGN_OR_RETURN(const std::string sha,
                       storage::Sha256File(writer_->temp_path()));
      if (sha != ToLower(finish_.sha256())) {
        return WithReason(
            absl::InvalidArgumentError(
                StrCat("SHA-256 of the received bytes is ", sha,
                       ", finish says ", finish_.sha256(), "; nothing stored")),
            "CHECKSUM_MISMATCH");
      }
      ASSIGN_OR_RETURN(const IngestResult ingest,
                       IngestScene(kind_, format, FileNameOf(metadata_),
                                   writer_->temp_path()));
      RETURN_IF_ERROR(CheckDeclaredCrs(metadata_.crs(), ingest));
      {
        // A broken stream after the finish message (client killed, RST,
        // server shutting down) also ends the reads as a half-close would;
        // only the call's cancellation tells them apart. The client gave up
        // or was told nothing was stored: store nothing.
        std::lock_guard<std::mutex> lock(mu_);
        if (cancelled_ || ctx_->IsCancelled()) {
          return absl::CancelledError(
              "upload cancelled or broken before it was stored; nothing "
              "stored");
        }
      }
      return Store(ingest);
    }();
  }

  absl::Status Store(const IngestResult& ingest) {
    storage::SceneRecord rec;
    rec.id = storage::NewId("scn");
    rec.name = metadata_.name();
    rec.kind = kind_;
    rec.format = ingest.format;
    rec.crs = CanonicalCrs(metadata_.crs());
    rec.size_bytes = writer_->size();
    rec.blob_id = rec.id;
    rec.stats_json = ToJson(ingest.stats);
    // The owner, for --quota-stored-mb, in the stats JSON (no schema
    // change; the API's SceneStats ignores the key when read back).
    if (nlohmann::json stats =
            nlohmann::json::parse(rec.stats_json, nullptr, false);
        stats.is_object()) {
      stats[kPrincipalLabel] = principal_;
      rec.stats_json = stats.dump();
    }
    if (deps_.quotas.stored_bytes > 0) {
      // Again at the end: concurrent uploads of one principal each passed
      // the check against what was stored when they began.
      ASSIGN_OR_RETURN(stored_before_, service_->StoredBytesOf(principal_));
      RETURN_IF_ERROR(CheckStoredQuota(writer_->size()));
    }
    rec.idempotency_key = metadata_.idempotency_key();
    rec.created_at_ms = deps_.clock();
    ASSIGN_OR_RETURN(rec.sha256, writer_->Commit(rec.blob_id));
    if (absl::Status s = deps_.store->PutScene(rec); !s.ok()) {
      deps_.blobs->Remove(rec.blob_id).IgnoreError();
      if (absl::IsAlreadyExists(s) && !rec.idempotency_key.empty()) {
        // A concurrent retry with the same key won: answer with its scene.
        ASSIGN_OR_RETURN(auto existing, deps_.store->FindSceneByIdempotencyKey(
                                            rec.idempotency_key));
        if (existing) {
          if (existing->sha256 != rec.sha256)
            return KeyReused(*existing, "payload");
          ToProto(*existing, response_);
          return absl::OkStatus();
        }
      }
      return s;
    }
    spdlog::info("scene {} '{}' stored from {}: {} {}, {} bytes", rec.id,
                 EscapeForLog(rec.name), peer_, SceneKindName(kind_),
                 rec.format, rec.size_bytes);
    ToProto(rec, response_);
    return absl::OkStatus();
  }

  // mu_ held.
  void FinishLocked(const absl::Status& s) {
    if (finished_) return;
    finished_ = true;
    if (!s.ok())
      spdlog::info("upload from {} rejected: {}", peer_,
                   EscapeForLog(s.ToString()));
    if (!validating_) writer_.reset();  // discard the partial file now
    // The slot is free once the client has its answer, not only at OnDone
    // (which may come later): a client may retry at once.
    ReleaseSlotLocked();
    Finish(ToGrpc(s));
  }

  // mu_ held (or the reactor is done).
  void ReleaseSlotLocked() {
    if (registered_ && !released_) {
      released_ = true;
      service_->ReleaseSlot(principal_);
    }
  }

  static std::string FileNameOf(const v1::SceneMetadata& m) {
    return m.file_name().empty() ? m.name() : m.file_name();
  }

  SceneService* service_;
  const ServiceDeps& deps_;
  grpc::CallbackServerContext* const ctx_;
  const std::string peer_;
  std::string principal_;
  int64_t stored_before_ = 0;  // the principal's bytes when it began
  v1::Scene* response_;
  std::mutex mu_;
  v1::UploadSceneRequest request_;
  v1::SceneMetadata metadata_;
  v1::UploadFinish finish_;
  storage::SceneKind kind_ = storage::SceneKind::kWaypoints;
  std::unique_ptr<storage::BlobWriter> writer_;
  int64_t last_activity_ms_ = 0;
  bool registered_ = false;
  bool released_ = false;
  bool finish_seen_ = false;
  bool finished_ = false;
  bool cancelled_ = false;
  bool validating_ = false;
  std::optional<storage::SceneRecord> existing_;
};

SceneService::SceneService(ServiceDeps deps, IngestExecutor* ingest)
    : deps_(std::move(deps)),
      ingest_(ingest),
      watchdog_([this] { Watchdog(); }) {}

SceneService::~SceneService() {
  {
    std::lock_guard<std::mutex> lock(mu_);
    stop_ = true;
  }
  stop_cv_.notify_all();
  watchdog_.join();
}

absl::Status SceneService::Register(UploadReactor* r,
                                    const std::string& principal) {
  std::lock_guard<std::mutex> lock(mu_);
  if (slots_.load() >= deps_.max_concurrent_uploads) {
    return WithReason(
        absl::ResourceExhaustedError(
            StrCat("the server is receiving ", deps_.max_concurrent_uploads,
                   " uploads, its limit; retry later")),
        "TOO_MANY_UPLOADS");
  }
  std::lock_guard<std::mutex> slots_lock(slots_mu_);
  int& mine = slots_per_principal_[principal];
  if (deps_.quotas.uploads > 0 && mine >= deps_.quotas.uploads) {
    const int used = mine;
    if (mine == 0) slots_per_principal_.erase(principal);
    return WithReason(
        absl::ResourceExhaustedError(StrCat(
            "principal ", EscapeForLog(principal), " has ", used,
            " uploads in progress; the per-principal limit --quota-uploads "
            "is ",
            deps_.quotas.uploads)),
        "QUOTA_UPLOADS");
  }
  ++mine;
  uploads_.insert(r);
  ++slots_;
  return absl::OkStatus();
}

absl::StatusOr<int64_t> SceneService::StoredBytesOf(
    const std::string& principal) const {
  int64_t bytes = 0;
  std::string token;
  do {
    auto page = deps_.store->ListScenes(500, token);
    if (!page.ok()) return page.status();
    for (const auto& scene : page->scenes) {
      const nlohmann::json stats =
          nlohmann::json::parse(scene.stats_json, nullptr, false);
      if (!stats.is_object()) continue;
      auto owner = stats.find(kPrincipalLabel);
      if (owner != stats.end() && owner->is_string() &&
          owner->get<std::string>() == principal) {
        bytes += scene.size_bytes;
      }
    }
    token = page->next_page_token;
  } while (!token.empty());
  return bytes;
}

void SceneService::Unregister(UploadReactor* r) {
  std::lock_guard<std::mutex> lock(mu_);
  uploads_.erase(r);
}

void SceneService::ReleaseSlot(const std::string& principal) {
  // slots_mu_, not mu_: this runs under an upload's mutex, which the
  // watchdog takes while holding mu_.
  std::lock_guard<std::mutex> lock(slots_mu_);
  --slots_;
  if (--slots_per_principal_[principal] <= 0)
    slots_per_principal_.erase(principal);
}

size_t SceneService::active_uploads() const {
  return static_cast<size_t>(slots_.load());
}

void SceneService::Watchdog() {
  const auto period = std::chrono::milliseconds(
      std::clamp<int64_t>(deps_.upload_idle_timeout_ms / 4, 50, 1000));
  std::unique_lock<std::mutex> lock(mu_);
  while (!stop_) {
    stop_cv_.wait_for(lock, period, [this] { return stop_; });
    if (stop_) break;
    // Lock order: mu_ (the set) -> the reactor's mutex. A reactor leaves
    // the set in OnDone before it is deleted, so every pointer here is live.
    const int64_t now = deps_.clock();
    for (UploadReactor* r : uploads_) r->CheckIdle(now);
  }
}

grpc::ServerReadReactor<v1::UploadSceneRequest>* SceneService::UploadScene(
    grpc::CallbackServerContext* ctx, v1::Scene* response) {
  return new UploadReactor(this, ctx, response);
}

grpc::ServerUnaryReactor* SceneService::GetScene(
    grpc::CallbackServerContext* ctx, const v1::GetSceneRequest* req,
    v1::Scene* resp) {
  if (auto who = deps_.gate->Authorize(ctx); !who.ok()) {
    return FinishUnary(ctx, who.status());
  }
  auto scene = deps_.store->GetScene(req->scene_id());
  if (scene.ok()) ToProto(*scene, resp);
  return FinishUnary(ctx, absl::IsNotFound(scene.status())
                              ? WithReason(scene.status(), "SCENE_NOT_FOUND")
                              : scene.status());
}

grpc::ServerUnaryReactor* SceneService::ListScenes(
    grpc::CallbackServerContext* ctx, const v1::ListScenesRequest* req,
    v1::ListScenesResponse* resp) {
  if (auto who = deps_.gate->Authorize(ctx); !who.ok()) {
    return FinishUnary(ctx, who.status());
  }
  const int size = req->page_size() == 0 ? kDefaultPageSize : req->page_size();
  auto page = deps_.store->ListScenes(size, req->page_token());
  if (page.ok()) {
    for (const auto& s : page->scenes) ToProto(s, resp->add_scenes());
    resp->set_next_page_token(page->next_page_token);
  }
  return FinishUnary(ctx, page.status());
}

grpc::ServerUnaryReactor* SceneService::DeleteScene(
    grpc::CallbackServerContext* ctx, const v1::DeleteSceneRequest* req,
    v1::DeleteSceneResponse*) {
  if (auto who = deps_.gate->Authorize(ctx); !who.ok()) {
    return FinishUnary(ctx, who.status());
  }
  auto deleted = deps_.store->DeleteScene(req->scene_id());
  if (deleted.ok()) {
    if (absl::Status s = deps_.blobs->Remove(deleted->blob_id); !s.ok()) {
      // The row is gone; an orphan blob is removed at the next start.
      spdlog::warn("scene {}: {}", deleted->id, s);
    }
    spdlog::info("scene {} deleted by {}", deleted->id, auth::CallPeer(ctx));
  }
  return FinishUnary(ctx, absl::IsNotFound(deleted.status())
                              ? WithReason(deleted.status(), "SCENE_NOT_FOUND")
                              : deleted.status());
}

grpc::ServerUnaryReactor* SceneService::GetSceneFootprints(
    grpc::CallbackServerContext* ctx, const v1::GetSceneFootprintsRequest* req,
    v1::GetSceneFootprintsResponse* resp) {
  return ServeSceneFootprints(deps_, ingest_, &footprints_, ctx, req, resp);
}

}  // namespace vantage::server
