// SubmitJob: arbitrary bytes decoded as a SubmitJobRequest, then every
// check server/job_service.cc JobService::Submit makes before the store:
// the request's own fields, the job type (FindJobKind), the params oneof
// (SubmittedParams) and the params mapped into the core options and
// validated (the kind's validate: ParamsFromProto through the VisitParams
// table, params_mapper.cc). Then the accepted params go through the JSON
// round trip a worker makes (ToJson, then FromJson into the params
// message), which must succeed for anything Submit accepted.

#include <cstdlib>

#include "server/convert.h"
#include "server/pipelines/registry.h"
#include "server/request_checks.h"
#include "vantage/v1/job.pb.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  using namespace vantage::server;
  vantage::v1::SubmitJobRequest request;
  if (!request.ParseFromArray(data, static_cast<int>(size))) return 0;
  if (!ValidateSubmitJobFields(request).ok()) return 0;
  auto kind = FindJobKind(request.type());
  if (!kind.ok()) return 0;
  auto params = SubmittedParams(request, **kind);
  if (!params.ok()) return 0;
  if (!(*kind)->validate(**params).ok()) return 0;
  // What the store keeps and the worker reads back (JobKind::run).
  const std::string json = ToJson(**params);
  std::unique_ptr<google::protobuf::Message> back((*params)->New());
  if (!FromJson(json, back.get()).ok()) std::abort();
  if (!(*kind)->validate(*back).ok()) std::abort();
  return 0;
}
