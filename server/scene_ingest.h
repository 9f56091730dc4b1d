#pragma once

#include <string>

#include "absl/status/statusor.h"
#include "storage/store.h"
#include "vantage/v1/scene.pb.h"

namespace vantage::server {

struct IngestResult {
  std::string format;  // resolved (inferred when none was given)
  v1::SceneStats stats;
};

// The format of the payload at `path` from the file name's extension, then
// from its first bytes; InvalidArgument if neither tells.
absl::StatusOr<std::string> InferFormat(storage::SceneKind kind,
                                        const std::string& name,
                                        const std::string& path);

// Checks that `format` suits `kind`, infers it if empty, and parses the
// payload at `path` with the core readers. Returns InvalidArgument with the
// parser's message (what and where) when the payload does not parse.
// `name` is the file name (or scene name) used to infer the format.
absl::StatusOr<IngestResult> IngestScene(storage::SceneKind kind,
                                         std::string format,
                                         const std::string& name,
                                         const std::string& path);

}  // namespace vantage::server
