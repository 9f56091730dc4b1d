#pragma once

// Runs scene validation (the parsers) off the gRPC callback threads, on a
// few threads of its own, under a memory budget: each task declares the
// peak memory it may need and waits until the budget has room; a task that
// could never fit is refused at once. This is what keeps a few large or
// hostile uploads from stalling every RPC or exhausting memory.
//
// Thread safety: Submit from any thread. The destructor runs what is queued
// and joins; destroy it only after the gRPC server has stopped.

#include <condition_variable>
#include <cstdint>
#include <deque>
#include <functional>
#include <mutex>
#include <thread>
#include <vector>

#include "absl/status/status.h"

namespace vantage::server {

class IngestExecutor {
 public:
  IngestExecutor(int threads, int64_t memory_budget_bytes);
  ~IngestExecutor();
  IngestExecutor(const IngestExecutor&) = delete;
  IngestExecutor& operator=(const IngestExecutor&) = delete;

  // Queues `task`, run once `estimated_bytes` fit in the budget.
  // ResourceExhausted (task not run) if they never can.
  absl::Status Submit(int64_t estimated_bytes, std::function<void()> task);

  int64_t budget_bytes() const { return budget_; }

 private:
  struct Task {
    int64_t bytes;
    std::function<void()> fn;
  };
  void Loop();

  std::mutex mu_;
  std::condition_variable cv_;
  std::deque<Task> queue_;
  int64_t in_use_ = 0;
  const int64_t budget_;
  bool stop_ = false;
  std::vector<std::thread> threads_;
};

// Peak memory the readers need to validate `size_bytes` of `format`, from
// measurements of the core readers (docs/architecture.md): a JSON DOM costs
// tens of bytes per input byte, streamed LAS almost nothing.
int64_t EstimateIngestBytes(const std::string& format, int64_t size_bytes);

}  // namespace vantage::server
