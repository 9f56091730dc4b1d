#pragma once

// A stable, machine-readable reason on an absl::Status, as a payload. The
// server sends it as google.rpc.ErrorInfo.reason, so clients branch on
// "IDEMPOTENCY_KEY_REUSED" instead of parsing messages. UPPER_SNAKE_CASE;
// once published a reason never changes meaning.

#include <optional>
#include <string>
#include <string_view>

#include "absl/status/status.h"
#include "absl/strings/cord.h"

namespace vantage {

inline constexpr char kReasonPayload[] = "vantage.dev/reason";

inline absl::Status WithReason(absl::Status status, std::string_view reason) {
  if (!status.ok())
    status.SetPayload(kReasonPayload, absl::Cord(std::string(reason)));
  return status;
}

inline std::optional<std::string> ReasonOf(const absl::Status& status) {
  const auto p = status.GetPayload(kReasonPayload);
  if (!p) return std::nullopt;
  return std::string(*p);
}

}  // namespace vantage
