#pragma once

// The one place where protobuf types meet core and storage types, and
// absl::Status meets grpc::Status (MAVSDK's translateToRpc* pattern).

#include <grpcpp/grpcpp.h>

#include <string>

#include "absl/status/status.h"
#include "absl/status/statusor.h"
#include "core/mission/mission.h"
#include "storage/store.h"
#include "vantage/v1/job.pb.h"
#include "vantage/v1/mission.pb.h"
#include "vantage/v1/scene.pb.h"

namespace vantage::server {

grpc::Status ToGrpc(const absl::Status& status);

// proto3 JSON with the .proto field names; what the store keeps.
std::string ToJson(const google::protobuf::Message& message);
absl::Status FromJson(const std::string& json, google::protobuf::Message* message);

absl::StatusOr<storage::SceneKind> SceneKindFromProto(v1::SceneKind kind);
v1::SceneKind SceneKindToProto(storage::SceneKind kind);
std::string_view SceneKindName(storage::SceneKind kind);

// Job type names as stored ("route") and their proto enum.
absl::StatusOr<std::string> JobTypeName(v1::JobType type);
v1::JobType JobTypeFromName(const std::string& name);

v1::JobState JobStateToProto(storage::JobState state);
absl::StatusOr<storage::JobState> JobStateFromProto(v1::JobState state);

void ToProto(const storage::SceneRecord& record, v1::Scene* out);
void ToProto(const storage::JobRecord& record, v1::Job* out);
// InvalidArgument / DataLoss if the stored payload does not parse.
absl::Status ToProto(const storage::EventRecord& record, v1::JobEvent* out);
void ToProto(const mission::Mission& mission, v1::Mission* out);

void SetTimestamp(int64_t ms, google::protobuf::Timestamp* out);

// InvalidArgument "<name> must have finite x, y, z" unless all three are.
absl::Status CheckFinite(const v1::Vec3& v, const std::string& name);

}  // namespace vantage::server
