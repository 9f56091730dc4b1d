#pragma once

// Caps this process's address space so that a test proves a reader refuses
// a hostile file *before* allocating for it: with the cap, a multi-gigabyte
// allocation fails instead of quietly succeeding on a large machine. Meant
// for the child of a gtest death test (EXPECT_EXIT), so the cap never
// outlives one check.

#include <sys/resource.h>
#include <unistd.h>

#include <chrono>
#include <cstdio>
#include <cstdlib>

#include "absl/status/status.h"

namespace vantage::testing {

// AddressSanitizer reserves terabytes of shadow memory up front, so a cap
// on the address space would break it; under ASan the checks run uncapped
// (the reader's size check still runs before any allocation).
#if defined(__SANITIZE_ADDRESS__)
inline constexpr bool kCanLimitAddressSpace = false;
#elif defined(__has_feature)
#if __has_feature(address_sanitizer)
inline constexpr bool kCanLimitAddressSpace = false;
#else
inline constexpr bool kCanLimitAddressSpace = true;
#endif
#else
inline constexpr bool kCanLimitAddressSpace = true;
#endif

// Limits the address space to what is mapped now plus `headroom_bytes`.
// Returns false when the limit could not be set.
inline bool LimitAddressSpace(unsigned long long headroom_bytes) {
  if (!kCanLimitAddressSpace) return true;
  unsigned long long pages = 0;
  std::FILE* f = std::fopen("/proc/self/statm", "r");
  if (f == nullptr) return false;
  const int got = std::fscanf(f, "%llu", &pages);
  std::fclose(f);
  if (got != 1) return false;
  const unsigned long long now =
      pages * static_cast<unsigned long long>(::sysconf(_SC_PAGESIZE));
  const rlimit limit{now + headroom_bytes, now + headroom_bytes};
  return ::setrlimit(RLIMIT_AS, &limit) == 0;
}

// The body of a death-test child: caps the address space, runs `read`
// (returning the reader's status) and exits 0 when it refused with
// InvalidArgument within a second, 1 otherwise, 3 when the cap could not be
// set. The status goes to stderr for the death test's matcher.
template <typename Read>
[[noreturn]] void ExitRefusedQuickly(Read read) {
  if (!LimitAddressSpace(64u << 20)) std::_Exit(3);
  const auto start = std::chrono::steady_clock::now();
  const absl::Status status = read();
  const double s =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - start)
          .count();
  std::fprintf(stderr, "%s\n", status.ToString().c_str());
  std::_Exit(
      status.code() == absl::StatusCode::kInvalidArgument && s < 1.0 ? 0 : 1);
}

}  // namespace vantage::testing
