#include "server/ingest_executor.h"

#include <algorithm>
#include <string>

#include "core/common/strings.h"

namespace vantage::server {

IngestExecutor::IngestExecutor(int threads, int64_t memory_budget_bytes)
    : budget_(memory_budget_bytes) {
  for (int i = 0; i < std::max(1, threads); ++i)
    threads_.emplace_back([this] { Loop(); });
}

IngestExecutor::~IngestExecutor() {
  {
    std::lock_guard<std::mutex> lock(mu_);
    stop_ = true;
  }
  cv_.notify_all();
  for (auto& t : threads_) t.join();
}

absl::Status IngestExecutor::Submit(int64_t estimated_bytes,
                                    std::function<void()> task) {
  if (estimated_bytes > budget_) {
    return absl::ResourceExhaustedError(
        StrCat("validating this scene needs about ", estimated_bytes >> 20,
               " MiB, more than the server's ingest budget of ", budget_ >> 20,
               " MiB (vantaged --ingest-memory-mb)"));
  }
  {
    std::lock_guard<std::mutex> lock(mu_);
    queue_.push_back({std::max<int64_t>(0, estimated_bytes), std::move(task)});
  }
  cv_.notify_all();
  return absl::OkStatus();
}

void IngestExecutor::Loop() {
  std::unique_lock<std::mutex> lock(mu_);
  while (true) {
    // FIFO: the head waits for room rather than being overtaken forever by
    // small tasks.
    cv_.wait(lock, [this] {
      return (stop_ && queue_.empty()) ||
             (!queue_.empty() && in_use_ + queue_.front().bytes <= budget_);
    });
    if (queue_.empty()) return;
    Task t = std::move(queue_.front());
    queue_.pop_front();
    in_use_ += t.bytes;
    lock.unlock();
    t.fn();
    lock.lock();
    in_use_ -= t.bytes;
    cv_.notify_all();
  }
}

int64_t EstimateIngestBytes(const std::string& format, int64_t size) {
  int64_t factor = 4;
  // CityJSON: vertices parse into 24-byte points, boundaries stay a DOM at
  // about 8-10x their text (measured on the core readers).
  if (format == "cityjson" || format == "cityjsonseq") factor = 12;
  if (format == "geojson") factor = 24;
  if (format == "las") return (int64_t{64} << 20);  // streamed in batches
  // LAZ: the same batches plus one chunk's compressed bytes, which a
  // hostile file can make as large as the file itself.
  if (format == "laz")
    return (int64_t{64} << 20) + std::min(size, int64_t{1} << 40);
  if (format == "csv") factor = 2;
  if (size > (int64_t{1} << 40))
    return INT64_MAX;  // never fits: no overflow below
  return (int64_t{16} << 20) + size * factor;
}

}  // namespace vantage::server
