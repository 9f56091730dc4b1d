#pragma once

// The persistence interface of vantage, as four focused interfaces:
//   SceneStore    (storage/scene_store.h)    scene metadata
//   JobQueue      (storage/job_queue.h)      jobs and the lease protocol
//   EventLog      (storage/event_log.h)      per-job events
//   ArtifactStore (storage/artifact_store.h) job outputs
// and `Store`, their union, which one backend implements. Code that needs
// one concern should take the narrow interface.
//
// storage/sqlite implements Store; a PostgreSQL implementation is to drop in
// behind the same interface (and pass tests/storage/store_conformance.cc),
// so nothing here assumes one process.
//
// Thread safety: every method may be called from any thread concurrently.

#include "storage/artifact_store.h"
#include "storage/change_feed.h"
#include "storage/event_log.h"
#include "storage/job_queue.h"
#include "storage/scene_store.h"

namespace vantage::storage {

class Store : public SceneStore,
              public JobQueue,
              public EventLog,
              public ArtifactStore {
 public:
  ~Store() override = default;
  // Push notification of changes by any replica (storage/change_feed.h),
  // owned by the store and valid for its lifetime; nullptr when the backend
  // has none (SQLite): callers poll.
  virtual ChangeFeed* change_feed() { return nullptr; }
};

}  // namespace vantage::storage
