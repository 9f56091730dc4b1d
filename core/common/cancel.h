#pragma once

#include <atomic>
#include <chrono>
#include <memory>

namespace vantage {

// Cooperative cancellation, the way OMPL's PlannerTerminationCondition is
// used: every pipeline stage takes a `const CancelToken&` and polls
// IsCancelled() often (at least every ~50 ms of work) and returns
// absl::CancelledError() when it is set.
//
// Thread safety: Cancel() and IsCancelled() may be called from any thread.
// The token is owned by whoever runs the stage (a worker) and must outlive
// the stage.
class CancelToken {
 public:
  CancelToken() = default;
  CancelToken(const CancelToken&) = delete;
  CancelToken& operator=(const CancelToken&) = delete;

  void Cancel() { cancelled_.store(true, std::memory_order_release); }
  bool IsCancelled() const {
    return cancelled_.load(std::memory_order_acquire);
  }

 private:
  std::atomic<bool> cancelled_{false};
};

// A token nobody cancels, for callers that do not need cancellation.
inline const CancelToken& NeverCancelled() {
  static const CancelToken* const kToken = new CancelToken();
  return *kToken;
}

}  // namespace vantage
