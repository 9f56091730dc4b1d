#pragma once

// The conformance suite of storage::Store: behaviour every implementation
// must have, written against the interface only. An implementation
// instantiates it with a factory, e.g. (tests/storage/sqlite_store_test.cc)
//
//   INSTANTIATE_TEST_SUITE_P(Sqlite, StoreConformanceTest,
//                            ::testing::Values(StoreFactory{"sqlite", ...}),
//                            StoreFactoryName);

#include <gtest/gtest.h>

#include <functional>
#include <memory>
#include <ostream>
#include <string>

#include "absl/status/statusor.h"
#include "storage/store.h"
#include "tests/support/temp_dir.h"

namespace vantage::storage {

struct StoreFactory {
  std::string name;
  // Opens the store kept in `dir` (a fresh temp dir per test). Called again
  // with the same dir it must open the same data: a second replica, or the
  // same store after a restart.
  std::function<absl::StatusOr<std::unique_ptr<Store>>(const std::string& dir)>
      open;
};

inline std::string StoreFactoryName(
    const ::testing::TestParamInfo<StoreFactory>& info) {
  return info.param.name;
}

// How gtest (and so ctest's test names) shows a factory: by its name.
inline void PrintTo(const StoreFactory& f, std::ostream* os) { *os << f.name; }

class StoreConformanceTest : public ::testing::TestWithParam<StoreFactory> {
 protected:
  void SetUp() override;
  // Another Store on the same data (a second replica).
  std::unique_ptr<Store> OpenAgain();

  ::vantage::testing::TempDir dir_;
  std::unique_ptr<Store> store_;
};

}  // namespace vantage::storage
