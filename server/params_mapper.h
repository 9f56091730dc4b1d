#pragma once

// Copies a typed params message (vantage.v1.RouteParams, RepairParams, ...)
// into a core options struct by field name, through the struct's
// VisitParams table (core/common/params.h): the only proto -> core mapping
// of job params. A field the caller left unset keeps the core default.
//
// Field types: double <-> double, int32 <-> int, int64 <-> int64_t,
// uint64 <-> uint64_t, bool <-> bool, vantage.v1.Vec3 <-> optional
// Eigen::Vector3d, repeated int32 <-> a class list (std::vector<uint8_t>;
// empty keeps the default, values must be 0-255), repeated Vec3 <->
// std::vector<Eigen::Vector3d> and repeated double <-> std::vector<double>
// (empty keeps the default; at most kMaxListParam entries), and enums by name:
// proto value FOO_BAR_LOCAL of enum FooBar is choice "local"; 0
// (FOO_BAR_UNSPECIFIED) keeps the default.

#include <google/protobuf/message.h>

#include <string>
#include <string_view>
#include <vector>

#include "absl/status/status.h"
#include "absl/status/statusor.h"
#include "core/common/params.h"

namespace vantage::server {

// Longest list param a client may send (one entry per drone at most).
inline constexpr int kMaxListParam = 1024;

class ProtoParamsReader {
 public:
  explicit ProtoParamsReader(const google::protobuf::Message& message)
      : message_(message) {}

  void Double(std::string_view name, double& value, const params::Spec& spec);
  void Int(std::string_view name, int& value, const params::Spec& spec);
  void Int64(std::string_view name, int64_t& value, const params::Spec& spec);
  void Uint64(std::string_view name, uint64_t& value, const params::Spec& spec);
  void Bool(std::string_view name, bool& value, const params::Spec& spec);
  void Enum(std::string_view name, int& index,
            const std::vector<std::string_view>& names,
            const params::Spec& spec);
  void OptionalVec3(std::string_view name,
                    std::optional<Eigen::Vector3d>& value,
                    const params::Spec& spec);
  void Classes(std::string_view name, std::vector<uint8_t>& value,
               const params::Spec& spec);
  void Vec3List(std::string_view name, std::vector<Eigen::Vector3d>& value,
                const params::Spec& spec);
  void DoubleList(std::string_view name, std::vector<double>& value,
                  const params::Spec& spec);

  // Internal if the table names a field the message lacks or types differ
  // (a programming error the registry test catches); InvalidArgument for
  // an enum value that is not a choice.
  absl::Status status() const { return status_; }

 private:
  // The field if present with `type`; null otherwise (status_ set on a
  // missing or mistyped field).
  const google::protobuf::FieldDescriptor* Set(std::string_view name,
                                               int cpp_type);
  // The repeated field if present with `cpp_type` and at most
  // kMaxListParam entries; null otherwise (status_ set).
  const google::protobuf::FieldDescriptor* Repeated(std::string_view name,
                                                    int cpp_type,
                                                    std::string_view what);
  const google::protobuf::Message& message_;
  absl::Status status_;
};

// Maps `message` into `options` (starting from the options' defaults) and
// validates the result: InvalidArgument naming the fields (with the
// violations payload for google.rpc.BadRequest).
template <typename Options>
absl::StatusOr<Options> ParamsFromProto(
    const google::protobuf::Message& message) {
  Options options;
  ProtoParamsReader reader(message);
  options.VisitParams(reader);
  if (!reader.status().ok()) return reader.status();
  if (absl::Status s = options.Validate(); !s.ok()) return s;
  return options;
}

// The choice name of proto enum value `value_name` of enum `enum_name`
// ("SOLVER_LOCAL" of "Solver" -> "local").
std::string EnumChoiceName(std::string_view enum_name,
                           std::string_view value_name);

}  // namespace vantage::server
