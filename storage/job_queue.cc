#include "storage/job_queue.h"

#include <nlohmann/json.hpp>

namespace vantage::storage {

std::string_view JobStateName(JobState state) {
  switch (state) {
    case JobState::kQueued:
      return "QUEUED";
    case JobState::kRunning:
      return "RUNNING";
    case JobState::kSucceeded:
      return "SUCCEEDED";
    case JobState::kFailed:
      return "FAILED";
    case JobState::kCancelled:
      return "CANCELLED";
  }
  return "JOB_STATE_UNSPECIFIED";
}

// The proto3 JSON form of vantage.v1.StateChange, so the server can parse
// it straight into the message.
std::string StateEventJson(JobState state, int attempt,
                           const std::string& message) {
  nlohmann::json j = {{"state", JobStateName(state)}, {"attempt", attempt}};
  if (!message.empty()) j["message"] = message;
  return j.dump();
}

}  // namespace vantage::storage
