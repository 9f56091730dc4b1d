#include "storage/ids.h"

#include <fmt/format.h>

#include <chrono>
#include <mutex>
#include <random>

namespace vantage::storage {

std::string NewId(std::string_view prefix) {
  static std::mutex mu;
  static std::mt19937_64 rng{
      std::random_device{}() ^
      static_cast<uint64_t>(
          std::chrono::steady_clock::now().time_since_epoch().count())};
  uint64_t r = 0;
  {
    std::lock_guard<std::mutex> lock(mu);
    r = rng();
  }
  const auto ms = std::chrono::duration_cast<std::chrono::milliseconds>(
                      std::chrono::system_clock::now().time_since_epoch())
                      .count();
  return fmt::format("{}-{:012x}{:016x}", prefix,
                     static_cast<uint64_t>(ms) & 0xffffffffffffULL, r);
}

}  // namespace vantage::storage
