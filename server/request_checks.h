#pragma once

// The checks the services make on a client's request before anything
// touches the store: SubmitJob's idempotency key and labels, UploadScene's
// metadata. In their own translation unit (no registry, no store) so that
// the libFuzzer targets of tests/fuzz can call exactly what the services
// call. Thread safety: pure functions.

#include <google/protobuf/map.h>

#include <cstddef>
#include <string>

#include "absl/status/status.h"
#include "vantage/v1/job.pb.h"
#include "vantage/v1/scene.pb.h"

namespace vantage::server {

inline constexpr size_t kMaxIdempotencyKey = 128;
inline constexpr size_t kMaxLabels = 32;
inline constexpr size_t kMaxLabelKey = 63;
inline constexpr size_t kMaxLabelValue = 256;
inline constexpr size_t kMaxLabelBytes = 4096;  // all keys and values together

// Job labels: at most kMaxLabels, kMaxLabelBytes in all, keys 1-63
// characters of [a-z0-9_.-], values at most kMaxLabelValue bytes.
// InvalidArgument naming the field (params::FieldError) otherwise.
absl::Status ValidateLabels(
    const google::protobuf::Map<std::string, std::string>& labels);

// SubmitJobRequest's own fields (idempotency key, labels); the type and
// params are the registry's (FindJobKind, SubmittedParams, validate).
absl::Status ValidateSubmitJobFields(const v1::SubmitJobRequest& request);

// UploadScene's metadata: name and file name at most 256 bytes,
// idempotency key at most kMaxIdempotencyKey, a CRS that geo::ValidateCrs
// accepts (EPSG:<code> or LOCAL). InvalidArgument naming the field.
absl::Status ValidateSceneMetadata(const v1::SceneMetadata& metadata);

}  // namespace vantage::server
