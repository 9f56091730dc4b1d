#include "server/request_checks.h"

#include "core/common/params.h"
#include "core/common/strings.h"
#include "core/geo/crs_transformer.h"

namespace vantage::server {

absl::Status ValidateLabels(
    const google::protobuf::Map<std::string, std::string>& labels) {
  size_t bytes = 0;
  for (const auto& [k, v] : labels) bytes += k.size() + v.size();
  if (bytes > kMaxLabelBytes) {
    return params::FieldError(
        "labels",
        StrCat("at most ", kMaxLabelBytes, " bytes of keys and values in all"));
  }
  if (labels.size() > kMaxLabels)
    return params::FieldError("labels",
                              StrCat("at most ", kMaxLabels, " labels"));
  for (const auto& [k, v] : labels) {
    bool ok = !k.empty() && k.size() <= kMaxLabelKey;
    for (const char c : k) {
      ok &= (c >= 'a' && c <= 'z') || (c >= '0' && c <= '9') || c == '_' ||
            c == '.' || c == '-';
    }
    if (!ok) {
      return params::FieldError(StrCat("labels.", k.substr(0, kMaxLabelKey)),
                                "keys are 1-63 characters of [a-z0-9_.-]");
    }
    if (v.size() > kMaxLabelValue) {
      return params::FieldError(
          StrCat("labels.", k),
          StrCat("values are at most ", kMaxLabelValue, " characters"));
    }
  }
  return absl::OkStatus();
}

absl::Status ValidateSubmitJobFields(const v1::SubmitJobRequest& request) {
  if (request.idempotency_key().size() > kMaxIdempotencyKey) {
    return params::FieldError("idempotency_key", "longer than 128 characters");
  }
  return ValidateLabels(request.labels());
}

absl::Status ValidateSceneMetadata(const v1::SceneMetadata& m) {
  if (m.name().size() > 256)
    return params::FieldError("metadata.name", "longer than 256 bytes");
  if (m.file_name().size() > 256)
    return params::FieldError("metadata.file_name", "longer than 256 bytes");
  if (m.idempotency_key().size() > kMaxIdempotencyKey)
    return params::FieldError("metadata.idempotency_key",
                              "longer than 128 characters");
  if (m.crs().empty())
    return params::FieldError("metadata.crs",
                              "is required (EPSG:<code> or LOCAL)");
  if (absl::Status s = geo::ValidateCrs(m.crs()); !s.ok()) {
    return params::FieldError("metadata.crs", std::string(s.message()));
  }
  return absl::OkStatus();
}

}  // namespace vantage::server
