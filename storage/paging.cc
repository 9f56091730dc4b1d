#include "storage/paging.h"

#include <cstdint>

#include "core/common/strings.h"

namespace vantage::storage {

absl::Status CheckPageSize(int page_size) {
  if (page_size < 1 || page_size > 1000) {
    return absl::InvalidArgumentError("page_size must be in 1..1000");
  }
  return absl::OkStatus();
}

absl::StatusOr<int64_t> PageCursor(const std::string& token) {
  if (token.empty()) return INT64_MAX;
  const auto v = ParseInt(token);
  if (!v || *v <= 0) return absl::InvalidArgumentError("invalid page_token");
  return *v;
}

}  // namespace vantage::storage
