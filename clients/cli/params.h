#pragma once

// Job params from the command line: `--params FILE.json` and repeatable
// `--set key=value`, into the job type's params message (RouteParams,
// RepairParams). The message's own descriptor is the table of names, types
// and enum choices, so a new field in the .proto needs no CLI change.
//
// `--set` values are typed: true/false are booleans, anything JSON reads as
// a number is a number, "\"...\"" is that string, anything else the text
// itself. Dotted keys nest (`takeoff.x=1`). Enum fields take the lowercase
// name of the value after the enum's prefix (`solver=ga` -> SOLVER_GA) or
// the full name. --set overrides the file, key by key.

#include <google/protobuf/descriptor.h>
#include <google/protobuf/generated_enum_reflection.h>
#include <google/protobuf/message.h>

#include <map>
#include <nlohmann/json.hpp>
#include <optional>
#include <set>
#include <string>
#include <string_view>
#include <vector>

#include "absl/status/status.h"
#include "absl/status/statusor.h"

namespace vantage::cli {

// The typed value of the text after '=' of a --set.
nlohmann::json ParseSetValue(std::string_view text);

// Applies one "a.b.c=value" to the JSON object `params`. INVALID_ARGUMENT
// when '=' or a key part is missing, when `seen` (the keys of earlier
// --set arguments) already has the key, or when a key is used both as a
// value and as an object.
absl::Status ApplySet(std::string_view assignment, nlohmann::json* params,
                      std::set<std::string>* seen);

// The JSON object in `path`. NOT_FOUND if unreadable, INVALID_ARGUMENT if
// it is not a JSON object.
absl::StatusOr<nlohmann::json> ReadParamsFile(const std::string& path);

// Sets the fields of `message` named by the keys of `params` (nested
// objects fill message fields; null leaves a field unset). INVALID_ARGUMENT
// naming the dotted key for an unknown key, a value of the wrong type, an
// integer out of range or an unknown enum choice. Leaves `message` partly
// filled on error.
absl::Status JsonToParams(const nlohmann::json& params,
                          google::protobuf::Message* message);

// The inverse of JsonToParams: the fields of `message` that are set, as
// JsonToParams takes them (nested messages as objects, vantage.v1.Vec3 as
// {"x", "y", "z"}, repeated fields as arrays, enums by their choice "ga",
// 64-bit integers as JSON numbers, not proto3 JSON's strings), so that
// JsonToParams(ParamsToJson(m)) rebuilds exactly `m`. Set means proto3
// presence: an `optional` field or a message when present, another
// scalar when not zero, an enum when not UNSPECIFIED, a list when not
// empty. An enum number the descriptor does not know is left out.
nlohmann::json ParamsToJson(const google::protobuf::Message& message);

// ReadParamsFile(params_file) (skipped if empty), then every --set, then
// JsonToParams into `message`.
absl::Status BuildParams(const std::string& params_file,
                         const std::vector<std::string>& sets,
                         google::protobuf::Message* message);

// Repeated `--label key=value` into `labels`. INVALID_ARGUMENT for a
// missing '=' or key, or a key given twice; the server checks the key
// alphabet and lengths.
absl::Status ParseLabels(const std::vector<std::string>& assignments,
                         std::map<std::string, std::string>* labels);

// Enum values by their CLI spelling: the lowercase name after the enum's
// prefix ("SOLVER_GA" -> "ga", "SCENE_KIND_CITY_MODEL" -> "city_model"; a
// '-' in `choice` reads as '_'), or the full name in any case. The
// UNSPECIFIED value is never a choice.
std::optional<int> EnumFromChoice(const google::protobuf::EnumDescriptor& type,
                                  std::string_view choice);
// "" for a value the descriptor does not know.
std::string EnumChoice(const google::protobuf::EnumDescriptor& type, int value);
// "local, ga".
std::string EnumChoices(const google::protobuf::EnumDescriptor& type);

template <typename E>
std::string Choice(E value) {
  return EnumChoice(*google::protobuf::GetEnumDescriptor<E>(),
                    static_cast<int>(value));
}

template <typename E>
std::optional<E> ParseChoice(std::string_view choice) {
  const auto v =
      EnumFromChoice(*google::protobuf::GetEnumDescriptor<E>(), choice);
  if (!v) return std::nullopt;
  return static_cast<E>(*v);
}

template <typename E>
std::string Choices() {
  return EnumChoices(*google::protobuf::GetEnumDescriptor<E>());
}

}  // namespace vantage::cli
