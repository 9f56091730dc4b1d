#pragma once

#include <cstdint>

#include "server/clock.h"
#include "server/event_hub.h"
#include "server/worker_pool.h"
#include "storage/blob_store.h"
#include "storage/store.h"

namespace vantage::server {

// What the gRPC services share. Owned by VantageServer; outlives them.
struct ServiceDeps {
  storage::Store* store = nullptr;
  storage::BlobStore* blobs = nullptr;
  EventHub* hub = nullptr;
  WorkerPool* workers = nullptr;
  Clock clock = SystemNowMs;
  int64_t max_upload_bytes = int64_t{1} << 30;
  int max_attempts = 3;
};

// Upload chunks above this are refused (RESOURCE_EXHAUSTED); the gRPC
// receive limit is set a little above it.
inline constexpr int64_t kMaxChunkBytes = 1 << 20;
inline constexpr int kDefaultPageSize = 100;

}  // namespace vantage::server
