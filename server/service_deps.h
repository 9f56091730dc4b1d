#pragma once

#include <cstdint>
#include <string>

#include "server/auth/gate.h"
#include "server/clock.h"
#include "server/event_hub.h"
#include "server/worker_pool.h"
#include "storage/blob_store.h"
#include "storage/store.h"

namespace vantage::server {

// Per-principal limits; 0: unlimited. Anonymous callers (auth off) are one
// principal.
struct Quotas {
  int uploads = 0;           // uploads in progress at once
  int64_t stored_bytes = 0;  // sum of the principal's scenes' sizes
  int queued_jobs = 0;       // the principal's jobs in state QUEUED
  int watch_streams = 0;     // open WatchJob streams
};

// The job label and scene stats key that record who created a job or scene
// (kept in existing columns: no schema change).
inline constexpr char kPrincipalLabel[] = "vantage.principal";

// What the gRPC services share. Owned by VantageServer; outlives them.
struct ServiceDeps {
  storage::Store* store = nullptr;
  storage::BlobStore* blobs = nullptr;
  EventHub* hub = nullptr;
  WorkerPool* workers = nullptr;
  Clock clock = SystemNowMs;
  // The limits are set from ServerOptions (whose defaults they are not
  // repeated in: see server.h).
  int64_t max_upload_bytes = 0;
  int max_attempts = 0;
  // WatchJob streams in total and per client host.
  int max_watch_streams = 0;
  int max_watch_streams_per_peer = 0;
  // UploadScene: concurrent uploads, idle deadline, and the free disk space
  // an upload must leave in the data dir.
  int max_concurrent_uploads = 0;
  int64_t upload_idle_timeout_ms = 0;
  int64_t min_free_disk_bytes = 0;
  int workers_count = 0;
  std::string data_dir;
  // Every handler's first step is gate->Authorize(context) (auth/gate.h);
  // never null in a running server.
  auth::Gate* gate = nullptr;
  // Per-principal quotas (docs/security.md); 0: unlimited.
  Quotas quotas;
};

// Upload chunks above this are refused (RESOURCE_EXHAUSTED); the gRPC
// receive limit is set a little above it.
inline constexpr int64_t kMaxChunkBytes = 1 << 20;
inline constexpr int kDefaultPageSize = 100;
// What a stock client accepts (gRPC's default receive limit); the server
// keeps every unary answer and stream message below it.
inline constexpr int64_t kMaxResponseBytes = 4 << 20;

}  // namespace vantage::server
