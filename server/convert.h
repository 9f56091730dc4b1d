#pragma once

// The one place where protobuf types meet core and storage types, and
// absl::Status meets grpc::Status (MAVSDK's translateToRpc* pattern).

#include <grpcpp/grpcpp.h>

#include <string>

#include "absl/status/status.h"
#include "absl/status/statusor.h"
#include "core/mission/mission.h"
#include "core/mission/mission_file.h"
#include "core/mission/mission_io.h"
#include "core/routing/fleet.h"
#include "core/routing/tsp_solver.h"
#include "storage/store.h"
#include "vantage/v1/job.pb.h"
#include "vantage/v1/mission.pb.h"
#include "vantage/v1/scene.pb.h"

namespace vantage::server {

// The gRPC status of `status`, with google.rpc.Status details: ErrorInfo
// (reason from the status' reason payload, else the code's name; domain
// "vantage.v1") and, for parameter errors, BadRequest field violations.
grpc::Status ToGrpc(const absl::Status& status);

// proto3 JSON with the .proto field names; what the store keeps. Requests
// parse strictly; `lenient` ignores unknown fields and enum names (stored
// data written by another version).
std::string ToJson(const google::protobuf::Message& message);
absl::Status FromJson(const std::string& json,
                      google::protobuf::Message* message, bool lenient = false);
// A state event's payload (storage::StateEventJson) as the API message.
absl::Status StateFromJson(const std::string& json, v1::StateChange* out);

absl::StatusOr<storage::SceneKind> SceneKindFromProto(v1::SceneKind kind);
v1::SceneKind SceneKindToProto(storage::SceneKind kind);
std::string_view SceneKindName(storage::SceneKind kind);

v1::JobState JobStateToProto(storage::JobState state);
absl::StatusOr<storage::JobState> JobStateFromProto(v1::JobState state);

void ToProto(const storage::SceneRecord& record, v1::Scene* out);
// A job as the API shows it: params typed from the stored JSON, the
// result only when `with_result` (GetJob, not ListJobs), and the artifact
// list.
void ToProto(const storage::JobRecord& record,
             const std::vector<storage::ArtifactInfo>& artifacts,
             bool with_result, v1::Job* out);
v1::RouteOutcome ToProto(routing::TspOutcome outcome);
v1::RouteOutcome ToProto(routing::FleetOutcome outcome);
v1::Solver SolverToProto(routing::FleetSolver solver);

// ListJobs summaries cut the error message to this many bytes (GetJob has
// it whole), so that a page stays far below a stock client's 4 MiB.
inline constexpr size_t kMaxSummaryErrorBytes = 1024;
// Error messages sent to clients are cut to this (trailers must fit 8 KiB).
inline constexpr size_t kMaxErrorMessageBytes = 2048;
// `s` cut to at most `max_bytes` (+ "...") without splitting a UTF-8
// character.
std::string TruncateUtf8(const std::string& s, size_t max_bytes);
// InvalidArgument / DataLoss if the stored payload does not parse.
absl::Status ToProto(const storage::EventRecord& record, v1::JobEvent* out);
void ToProto(const mission::Mission& mission, v1::Mission* out);
// By name: MISSION_FORMAT_QGC_PLAN is mission format "qgc-plan";
// UNSPECIFIED is JSON. InvalidArgument (field "format") for a number the
// API does not define.
absl::StatusOr<mission::MissionFormat> MissionFormatFromProto(
    v1::MissionFormat format);
v1::MissionFormat MissionFormatToProto(mission::MissionFormat format);
// The request's firmware / gimbal command / DJI height mode (UNSPECIFIED:
// the ExportOptions defaults). InvalidArgument naming the field for an
// undefined number.
absl::StatusOr<mission::ExportOptions> ExportOptionsFromProto(
    const v1::ExportMissionRequest& request);

void SetTimestamp(int64_t ms, google::protobuf::Timestamp* out);

}  // namespace vantage::server
