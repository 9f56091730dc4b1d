#include "server/mission_service.h"

#include "core/common/params.h"
#include "core/common/status_macros.h"
#include "core/common/status_reason.h"
#include "core/common/strings.h"
#include "core/mission/mission_io.h"
#include "server/convert.h"
#include "server/ingest_executor.h"
#include "server/job_pipeline.h"
#include "server/mission_preview.h"
#include "server/reactors.h"

namespace vantage::server {

namespace {

absl::StatusOr<mission::Mission> LoadMission(const ServiceDeps& deps,
                                             const std::string& job_id,
                                             int uav_index) {
  RETURN_IF_ERROR(
      SucceededJob(*deps.store, job_id, "missions exist once it SUCCEEDED")
          .status());
  if (uav_index < 0)
    return absl::InvalidArgumentError("uav_index must be >= 0");
  auto art = deps.store->GetArtifact(job_id, MissionArtifactName(uav_index));
  if (absl::IsNotFound(art.status())) {
    return absl::NotFoundError(
        StrCat("job '", job_id, "' has no mission for uav ", uav_index));
  }
  if (!art.ok()) return art.status();
  auto m = mission::MissionFromJson(art->data);
  if (!m.ok())
    return absl::DataLossError(
        StrCat("stored mission unreadable: ", m.status().message()));
  return m;
}

}  // namespace

grpc::ServerUnaryReactor* MissionService::GetMission(
    grpc::CallbackServerContext* ctx, const v1::GetMissionRequest* req,
    v1::Mission* resp) {
  if (auto who = deps_.gate->Authorize(ctx); !who.ok()) {
    return FinishUnary(ctx, who.status());
  }
  auto m = LoadMission(deps_, req->job_id(), req->uav_index());
  if (m.ok()) {
    ToProto(*m, resp);
    resp->set_job_id(req->job_id());
  }
  return FinishUnary(ctx, m.status());
}

grpc::ServerWriteReactor<v1::ExportMissionChunk>* MissionService::ExportMission(
    grpc::CallbackServerContext* ctx, const v1::ExportMissionRequest* req) {
  using Reactor = BytesWriteReactor<v1::ExportMissionChunk>;
  if (auto who = deps_.gate->Authorize(ctx); !who.ok()) {
    return new Reactor(who.status(), nullptr);
  }
  const absl::StatusOr<mission::MissionFormat> format =
      MissionFormatFromProto(req->format());
  if (!format.ok()) return new Reactor(format.status(), nullptr);
  const absl::StatusOr<mission::ExportOptions> options =
      ExportOptionsFromProto(*req);
  if (!options.ok()) return new Reactor(options.status(), nullptr);
  if (req->part() < 0) {
    return new Reactor(params::FieldError("part", "must be >= 0"), nullptr);
  }
  auto m = LoadMission(deps_, req->job_id(), req->uav_index());
  if (!m.ok()) return new Reactor(m.status(), nullptr);
  absl::StatusOr<std::vector<mission::MissionFile>> files =
      mission::ExportMission(*m, *format, *options);
  if (!files.ok()) return new Reactor(files.status(), nullptr);
  const int part_count = static_cast<int>(files->size());
  if (req->part() >= part_count) {
    return new Reactor(
        absl::OutOfRangeError(StrCat(
            "part ", req->part(), " of a ", mission::MissionFormatName(*format),
            " export with ", part_count, part_count == 1 ? " file" : " files")),
        nullptr);
  }
  mission::MissionFile& file = (*files)[static_cast<size_t>(req->part())];
  const std::string filename = StrCat(req->job_id(), ".uav", req->uav_index(),
                                      file.name_suffix, ".", file.extension);
  const std::string media_type = file.media_type;
  return new Reactor(std::move(file.data), [filename, media_type, part_count](
                                               v1::ExportMissionChunk* c) {
    c->set_media_type(media_type);
    c->set_filename(filename);
    c->set_part_count(part_count);
  });
}

grpc::ServerUnaryReactor* MissionService::GetMissionPreview(
    grpc::CallbackServerContext* ctx, const v1::GetMissionPreviewRequest* req,
    v1::MissionPreview* resp) {
  if (auto who = deps_.gate->Authorize(ctx); !who.ok()) {
    return FinishUnary(ctx, who.status());
  }
  const absl::StatusOr<PreviewSize> size =
      CheckPreviewSize(req->width_px(), req->height_px());
  if (!size.ok()) return FinishUnary(ctx, size.status());
  grpc::ServerUnaryReactor* reactor = ctx->DefaultReactor();
  const ServiceDeps& deps = deps_;
  auto render = [&deps, reactor, resp, job_id = req->job_id(), sz = *size] {
    absl::StatusOr<JobPreview> p;
    // The readers and Cairo return errors, but whatever throws must end
    // this RPC, not leave it open.
    try {
      p = RenderJobPreview(*deps.store, *deps.blobs, job_id, sz);
    } catch (const std::bad_alloc&) {
      p = absl::ResourceExhaustedError("not enough memory for the preview");
    } catch (const std::exception& e) {
      p = absl::InternalError(StrCat("preview failed: ", e.what()));
    }
    absl::Status st = p.status();
    if (p.ok() &&
        static_cast<int64_t>(p->png.size()) > kMaxResponseBytes - (64 << 10)) {
      st = absl::ResourceExhaustedError(
          StrCat("the preview PNG is ", p->png.size(),
                 " bytes, above the 4 MiB a response may carry; ask for a "
                 "smaller width_px / height_px"));
    } else if (p.ok()) {
      resp->set_png(std::move(p->png));
      resp->set_media_type("image/png");
      resp->set_width_px(p->width_px);
      resp->set_height_px(p->height_px);
      resp->set_filename(p->filename);
    }
    reactor->Finish(ToGrpc(st));
  };
  if (executor_ == nullptr) {
    render();
    return reactor;
  }
  const absl::Status queued = executor_->Submit(
      EstimatePreviewBytes(*deps_.store, req->job_id(), *size),
      std::move(render));
  if (!queued.ok()) reactor->Finish(ToGrpc(queued));
  return reactor;
}

}  // namespace vantage::server
