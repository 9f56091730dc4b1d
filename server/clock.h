#pragma once

#include <chrono>
#include <cstdint>
#include <functional>

namespace vantage::server {

// Milliseconds since the Unix epoch; injectable so tests can move time.
using Clock = std::function<int64_t()>;

inline int64_t SystemNowMs() {
  return std::chrono::duration_cast<std::chrono::milliseconds>(
             std::chrono::system_clock::now().time_since_epoch())
      .count();
}

}  // namespace vantage::server
