#pragma once

#include <string>
#include <string_view>

namespace vantage::storage {

// A new unique id: `prefix` + 12 hex digits of milliseconds since the epoch +
// 16 random hex digits, e.g. "job-018c5f2a9b3e4f1c2d3e4f5a6b7c". Sorts by
// creation time; unique across replicas without coordination.
std::string NewId(std::string_view prefix);

}  // namespace vantage::storage
