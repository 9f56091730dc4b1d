#pragma once

#include <string>
#include <string_view>

#include "absl/status/statusor.h"
#include "core/mission/mission.h"

namespace vantage::mission {

enum class MissionFormat { kJson, kCsv };

// "json" or "csv" (any case); InvalidArgument naming the known formats
// otherwise.
absl::StatusOr<MissionFormat> ParseMissionFormat(std::string_view name);
std::string_view MediaType(MissionFormat format);
std::string_view FileExtension(MissionFormat format);

// The vantage mission JSON document ("format": "vantage.mission.v1"):
// angles in degrees, coordinates in the scene CRS and WGS84. It is also how
// missions are stored, so MissionFromJson(MissionToJson(m)) == m up to
// degree/radian rounding.
std::string MissionToJson(const Mission& mission);
absl::StatusOr<Mission> MissionFromJson(std::string_view json);

// One row per waypoint with a header row; angles in degrees; actions
// separated by '|'.
std::string MissionToCsv(const Mission& mission);

absl::StatusOr<std::string> ExportMission(const Mission& mission,
                                          MissionFormat format);

}  // namespace vantage::mission
