#include "server/scene_service.h"

#include <spdlog/spdlog.h>

#include "core/common/strings.h"
#include "core/geo/crs_transformer.h"
#include "server/convert.h"
#include "server/reactors.h"
#include "server/scene_ingest.h"
#include "storage/ids.h"

namespace vantage::server {

namespace {


absl::Status ValidateMetadata(const v1::SceneMetadata& m) {
  if (m.name().size() > 256) return absl::InvalidArgumentError("name longer than 256 bytes");
  if (m.crs().empty()) {
    return absl::InvalidArgumentError("crs is required (EPSG:<code> or LOCAL)");
  }
  return geo::ValidateCrs(m.crs());
}

// One upload: metadata, then chunks streamed straight into a blob file.
class UploadReactor final : public grpc::ServerReadReactor<v1::UploadSceneRequest> {
 public:
  UploadReactor(const ServiceDeps& deps, v1::Scene* response) : deps_(deps), response_(response) {
    StartRead(&request_);
  }

  void OnReadDone(bool ok) override {
    if (!ok) {  // the client half-closed: all chunks are in
      Complete();
      return;
    }
    if (absl::Status s = Handle(); !s.ok()) {
      Fail(s);
      return;
    }
    StartRead(&request_);
  }

  void OnDone() override { delete this; }

 private:
  absl::Status Handle() {
    if (request_.has_metadata()) {
      if (writer_) return absl::InvalidArgumentError("metadata sent twice");
      metadata_ = request_.metadata();
      auto kind = SceneKindFromProto(metadata_.kind());
      if (!kind.ok()) return kind.status();
      kind_ = *kind;
      if (absl::Status s = ValidateMetadata(metadata_); !s.ok()) return s;
      auto w = deps_.blobs->NewWriter();
      if (!w.ok()) return w.status();
      writer_ = std::move(*w);
      return absl::OkStatus();
    }
    if (request_.has_chunk()) {
      if (!writer_) return absl::InvalidArgumentError("the first message must carry metadata");
      const auto& c = request_.chunk();
      if (c.offset() != writer_->size()) {
        return absl::InvalidArgumentError(StrCat("chunk at offset ", c.offset(), " out of order: ",
                                                 writer_->size(), " bytes received so far"));
      }
      if (static_cast<int64_t>(c.data().size()) > kMaxChunkBytes) {
        return absl::ResourceExhaustedError(StrCat("chunk of ", c.data().size(),
                                                   " bytes exceeds the limit of ", kMaxChunkBytes));
      }
      if (writer_->size() + static_cast<int64_t>(c.data().size()) > deps_.max_upload_bytes) {
        return absl::ResourceExhaustedError(StrCat("scene exceeds the upload limit of ",
                                                   deps_.max_upload_bytes >> 20, " MiB"));
      }
      return writer_->Append(c.data());
    }
    return absl::InvalidArgumentError("empty upload message");
  }

  void Complete() {
    if (!writer_) {
      Fail(absl::InvalidArgumentError("upload without metadata"));
      return;
    }
    if (writer_->size() == 0) {
      Fail(absl::InvalidArgumentError("empty scene: no bytes uploaded"));
      return;
    }
    auto ingest = IngestScene(kind_, metadata_.format(),
                              metadata_.file_name().empty() ? metadata_.name() : metadata_.file_name(),
                              writer_->temp_path());
    if (!ingest.ok()) {
      Fail(ingest.status());
      return;
    }
    storage::SceneRecord rec;
    rec.id = storage::NewId("scn");
    rec.name = metadata_.name();
    rec.kind = kind_;
    rec.format = ingest->format;
    rec.crs = geo::IsLocalCrs(metadata_.crs()) ? std::string("LOCAL") : ToUpper(metadata_.crs());
    rec.size_bytes = writer_->size();
    rec.blob_id = rec.id;
    rec.stats_json = ToJson(ingest->stats);
    rec.created_at_ms = deps_.clock();
    auto sha = writer_->Commit(rec.blob_id);
    if (!sha.ok()) {
      Fail(sha.status());
      return;
    }
    rec.sha256 = *sha;
    if (absl::Status s = deps_.store->PutScene(rec); !s.ok()) {
      deps_.blobs->Remove(rec.blob_id).IgnoreError();
      Fail(s);
      return;
    }
    spdlog::info("scene {} '{}' stored: {} {}, {} bytes", rec.id, rec.name, SceneKindName(kind_),
                 rec.format, rec.size_bytes);
    ToProto(rec, response_);
    Finish(grpc::Status::OK);
  }

  void Fail(const absl::Status& s) {
    spdlog::info("upload rejected: {}", s);
    writer_.reset();  // discard the partial file now
    Finish(ToGrpc(s));
  }

  const ServiceDeps& deps_;
  v1::Scene* response_;
  v1::UploadSceneRequest request_;
  v1::SceneMetadata metadata_;
  storage::SceneKind kind_ = storage::SceneKind::kWaypoints;
  std::unique_ptr<storage::BlobWriter> writer_;
};

}  // namespace

grpc::ServerReadReactor<v1::UploadSceneRequest>* SceneService::UploadScene(
    grpc::CallbackServerContext*, v1::Scene* response) {
  return new UploadReactor(deps_, response);
}

grpc::ServerUnaryReactor* SceneService::GetScene(grpc::CallbackServerContext* ctx,
                                                 const v1::GetSceneRequest* req,
                                                 v1::Scene* resp) {
  auto scene = deps_.store->GetScene(req->scene_id());
  if (scene.ok()) ToProto(*scene, resp);
  return FinishUnary(ctx, scene.status());
}

grpc::ServerUnaryReactor* SceneService::ListScenes(grpc::CallbackServerContext* ctx,
                                                   const v1::ListScenesRequest* req,
                                                   v1::ListScenesResponse* resp) {
  const int size = req->page_size() == 0 ? kDefaultPageSize : req->page_size();
  auto page = deps_.store->ListScenes(size, req->page_token());
  if (page.ok()) {
    for (const auto& s : page->scenes) ToProto(s, resp->add_scenes());
    resp->set_next_page_token(page->next_page_token);
  }
  return FinishUnary(ctx, page.status());
}

grpc::ServerUnaryReactor* SceneService::DeleteScene(grpc::CallbackServerContext* ctx,
                                                    const v1::DeleteSceneRequest* req,
                                                    v1::DeleteSceneResponse*) {
  auto deleted = deps_.store->DeleteScene(req->scene_id());
  if (deleted.ok()) {
    if (absl::Status s = deps_.blobs->Remove(deleted->blob_id); !s.ok()) {
      // The row is gone; an orphan blob is removed at the next start.
      spdlog::warn("scene {}: {}", deleted->id, s);
    }
    spdlog::info("scene {} deleted", deleted->id);
  }
  return FinishUnary(ctx, deleted.status());
}

}  // namespace vantage::server
