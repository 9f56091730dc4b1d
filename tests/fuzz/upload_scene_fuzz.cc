// UploadScene's first message: arbitrary bytes decoded as an
// UploadSceneRequest (as gRPC decodes the client's frame), then the
// metadata checks server/scene_service.cc makes before it opens a blob
// (ValidateSceneMetadata: sizes, geo::ValidateCrs through PROJ).

#include "server/request_checks.h"
#include "vantage/v1/scene.pb.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  vantage::v1::UploadSceneRequest request;
  if (!request.ParseFromArray(data, static_cast<int>(size))) return 0;
  if (request.has_metadata()) {
    (void)vantage::server::ValidateSceneMetadata(request.metadata());
  }
  return 0;
}
