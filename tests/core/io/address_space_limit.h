#pragma once

// Caps this process's address space so that a test proves a reader refuses
// a hostile file *before* allocating for it: with the cap, a multi-gigabyte
// allocation fails instead of quietly succeeding on a large machine. Meant
// for the child of a gtest death test (EXPECT_EXIT), so the cap never
// outlives one check.

#include <sys/resource.h>
#include <unistd.h>

#include <cstdio>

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

}  // namespace vantage::testing
