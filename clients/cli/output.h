#pragma once

// Printing API messages: proto3 JSON with the .proto field names (what
// scripts and `--params FILE.json` use), and the CLI's spelling of enums.

#include <google/protobuf/message.h>

#include <nlohmann/json.hpp>
#include <string>

namespace vantage::cli {

// Proto3 JSON, field names as in the .proto, indented.
std::string ToJson(const google::protobuf::Message& message);
nlohmann::json ToJsonValue(const google::protobuf::Message& message);

// Proto3 JSON on one line (a stream of events as JSON Lines).
std::string ToJsonLine(const google::protobuf::Message& message);

// Prints ToJson(message) and a newline on stdout.
void PrintJson(const google::protobuf::Message& message);
// PrintJson with every scalar field, zeros included (a mission's waypoints
// carry heading_deg 0 = north and gimbal_pitch_deg 0 = horizontal).
void PrintJsonAllFields(const google::protobuf::Message& message);
void PrintJson(const nlohmann::json& value);

// "1.5 MiB"; bytes below 1 KiB as "512 B".
std::string HumanBytes(double bytes);

}  // namespace vantage::cli
