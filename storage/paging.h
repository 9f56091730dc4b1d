#pragma once

// Page tokens shared by every Store implementation: newest first by a
// monotonically increasing row number, the token is the last number seen
// (decimal). Both backends must accept and refuse the same tokens, so they
// share this one definition.

#include <cstdint>
#include <string>

#include "absl/status/status.h"
#include "absl/status/statusor.h"

namespace vantage::storage {

// InvalidArgument unless page_size is in 1..1000.
absl::Status CheckPageSize(int page_size);
// The cursor a token stands for: INT64_MAX for the first page (empty token);
// InvalidArgument for anything but a positive decimal.
absl::StatusOr<int64_t> PageCursor(const std::string& token);

}  // namespace vantage::storage
