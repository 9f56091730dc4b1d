#pragma once

// The mission preview of a job (MissionService.GetMissionPreview, and the
// REST face's preview.png): gathers what the job flew and the scenes it
// flew over from the store, and renders them with core/report/preview.h.
//
// What is drawn, all in the missions' planning CRS (docs/preview.md):
//  - city model scenes: every building's ground outline; mesh scenes: the
//    plan silhouette of their up-facing triangles; point clouds: their
//    bbox (from the upload's stats, no payload read); waypoint and camera
//    scenes are not drawn themselves (the routes visit the waypoints);
//  - the ROIs of a repair job (artifact rois.json, in the city model's
//    CRS);
//  - every mission (artifacts mission/<k>): its route in flying order, its
//    home, its survey waypoints as viewpoints.
// A scene deleted since the job ran, or whose CRS cannot be brought into
// the planning CRS, is left out and the image's subtitle says so.
//
// Thread safety: RenderJobPreview only reads the store and blob files and
// may run on any thread; it reads whole scene payloads (a city model's
// JSON DOM), so the service runs it on the ingest executor under its
// memory budget (EstimatePreviewBytes).

#include <cstdint>
#include <string>
#include <string_view>

#include "absl/status/statusor.h"
#include "storage/blob_store.h"
#include "storage/store.h"

namespace vantage::server {

inline constexpr int kDefaultPreviewWidthPx = 1600;
inline constexpr int kDefaultPreviewHeightPx = 1200;
// The API's cap (a 4096 x 4096 ARGB surface is 64 MiB); the core renderer
// accepts up to 8192.
inline constexpr int kMaxPreviewSidePx = 4096;
inline constexpr int kMinPreviewSidePx = 32;

struct PreviewSize {
  int width_px = kDefaultPreviewWidthPx;
  int height_px = kDefaultPreviewHeightPx;
};

// The request's size with 0 meaning the default (each side separately).
// InvalidArgument (a field violation naming width_px / height_px) for a
// negative side or one outside kMinPreviewSidePx..kMaxPreviewSidePx.
absl::StatusOr<PreviewSize> CheckPreviewSize(int width_px, int height_px);

struct JobPreview {
  std::string png;
  int width_px = 0;
  int height_px = 0;
  std::string filename;  // "<job_id>.preview.png"
};

// The job if it SUCCEEDED (its missions exist only then): NotFound with
// reason JOB_NOT_FOUND for an unknown job, FailedPrecondition naming its
// state and ending in `why` otherwise. Shared by MissionService and
// RenderJobPreview.
absl::StatusOr<storage::JobRecord> SucceededJob(storage::Store& store,
                                                const std::string& job_id,
                                                std::string_view why);

// NotFound (reason JOB_NOT_FOUND) for an unknown job; FailedPrecondition
// for a job without missions (not SUCCEEDED, or none stored); DataLoss for
// an unreadable stored mission; what the renderer returns otherwise.
absl::StatusOr<JobPreview> RenderJobPreview(storage::Store& store,
                                            const storage::BlobStore& blobs,
                                            const std::string& job_id,
                                            const PreviewSize& size);

// Peak memory a RenderJobPreview of this size over these scenes may need:
// the surface, the PNG and the readers of the scene payloads it parses
// (EstimateIngestBytes).
int64_t EstimatePreviewBytes(storage::Store& store, const std::string& job_id,
                             const PreviewSize& size);

}  // namespace vantage::server
