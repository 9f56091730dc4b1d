#include "server/mission_service.h"

#include "core/common/status_macros.h"
#include "core/common/strings.h"
#include "core/mission/mission_io.h"
#include "server/convert.h"
#include "server/job_pipeline.h"

namespace vantage::server {

namespace {

constexpr size_t kExportChunkBytes = 256 * 1024;

absl::StatusOr<mission::Mission> LoadMission(const ServiceDeps& deps, const std::string& job_id,
                                             int uav_index) {
  ASSIGN_OR_RETURN(const storage::JobRecord job, deps.store->GetJob(job_id));
  if (job.state != storage::JobState::kSucceeded) {
    return absl::FailedPreconditionError(StrCat("job '", job_id, "' is ",
                                                storage::JobStateName(job.state),
                                                "; missions exist once it SUCCEEDED"));
  }
  if (uav_index < 0) return absl::InvalidArgumentError("uav_index must be >= 0");
  auto art = deps.store->GetArtifact(job_id, MissionArtifactName(uav_index));
  if (absl::IsNotFound(art.status())) {
    return absl::NotFoundError(StrCat("job '", job_id, "' has no mission for uav ", uav_index));
  }
  if (!art.ok()) return art.status();
  auto m = mission::MissionFromJson(art->data);
  if (!m.ok()) return absl::DataLossError(StrCat("stored mission unreadable: ", m.status().message()));
  return m;
}

// Streams a prepared file in chunks.
class ExportReactor final : public grpc::ServerWriteReactor<v1::ExportMissionChunk> {
 public:
  ExportReactor(absl::StatusOr<std::string> data, std::string media_type, std::string filename)
      : media_type_(std::move(media_type)), filename_(std::move(filename)) {
    if (!data.ok()) {
      Finish(ToGrpc(data.status()));
      return;
    }
    data_ = std::move(*data);
    Next();
  }
  void OnWriteDone(bool ok) override {
    if (!ok) {
      Finish(grpc::Status(grpc::StatusCode::CANCELLED, "stream closed"));
      return;
    }
    Next();
  }
  void OnDone() override { delete this; }

 private:
  void Next() {
    if (!first_ && offset_ >= data_.size()) {
      Finish(grpc::Status::OK);
      return;
    }
    chunk_.Clear();
    if (first_) {
      chunk_.set_media_type(media_type_);
      chunk_.set_filename(filename_);
      first_ = false;
    }
    const size_t n = std::min(kExportChunkBytes, data_.size() - offset_);
    chunk_.set_data(data_.substr(offset_, n));
    offset_ += n;
    StartWrite(&chunk_);
  }

  std::string data_;
  std::string media_type_;
  std::string filename_;
  size_t offset_ = 0;
  bool first_ = true;
  v1::ExportMissionChunk chunk_;
};

}  // namespace

grpc::ServerUnaryReactor* MissionService::GetMission(grpc::CallbackServerContext* ctx,
                                                     const v1::GetMissionRequest* req,
                                                     v1::Mission* resp) {
  auto m = LoadMission(deps_, req->job_id(), req->uav_index());
  if (m.ok()) {
    ToProto(*m, resp);
    resp->set_job_id(req->job_id());
  }
  auto* r = ctx->DefaultReactor();
  r->Finish(ToGrpc(m.status()));
  return r;
}

grpc::ServerWriteReactor<v1::ExportMissionChunk>* MissionService::ExportMission(
    grpc::CallbackServerContext*, const v1::ExportMissionRequest* req) {
  auto format = mission::ParseMissionFormat(req->format().empty() ? "json" : req->format());
  if (!format.ok()) return new ExportReactor(format.status(), "", "");
  auto m = LoadMission(deps_, req->job_id(), req->uav_index());
  if (!m.ok()) return new ExportReactor(m.status(), "", "");
  const std::string filename = StrCat(req->job_id(), "-uav", req->uav_index(), ".",
                                      mission::FileExtension(*format));
  return new ExportReactor(mission::ExportMission(*m, *format),
                           std::string(mission::MediaType(*format)), filename);
}

}  // namespace vantage::server
