#pragma once

// The drone colours of every vantage plot: the mission preview PNG
// (core/report/preview.h) and the web dashboard (clients/dashboard) draw
// drone k in DroneColour(k), so a printed work order and the screen agree.
//
// The list is the Okabe-Ito palette (Okabe & Ito, "Color Universal Design",
// 2008), which stays distinguishable under protanopia, deuteranopia and
// tritanopia, reordered so that the first drones get the colours with the
// most contrast on a white map and against each other; its black comes
// last (footprint outlines and text are dark grey). Drone k >= 8 reuses
// colour k % 8; the preview then dashes the route (cycle 1: dashed, 2:
// dotted, ...) so two drones never look the same. docs/preview.md lists
// the table; keep it and the dashboard's copy equal to this one.

#include <array>
#include <cstdint>
#include <string_view>

namespace vantage::report {

struct Rgb {
  uint8_t r = 0;
  uint8_t g = 0;
  uint8_t b = 0;
  friend bool operator==(const Rgb&, const Rgb&) = default;
};

struct PaletteEntry {
  std::string_view name;  // Okabe-Ito's name
  std::string_view hex;   // "#RRGGBB", what the dashboard's CSS uses
  Rgb rgb;
};

inline constexpr std::array<PaletteEntry, 8> kDronePalette = {{
    {"blue", "#0072B2", {0x00, 0x72, 0xB2}},
    {"vermillion", "#D55E00", {0xD5, 0x5E, 0x00}},
    {"bluish green", "#009E73", {0x00, 0x9E, 0x73}},
    {"reddish purple", "#CC79A7", {0xCC, 0x79, 0xA7}},
    {"orange", "#E69F00", {0xE6, 0x9F, 0x00}},
    {"sky blue", "#56B4E9", {0x56, 0xB4, 0xE9}},
    {"yellow", "#F0E442", {0xF0, 0xE4, 0x42}},
    {"black", "#000000", {0x00, 0x00, 0x00}},
}};

// Colour of drone `uav_index` (>= 0; negative counts as 0).
inline Rgb DroneColour(int uav_index) {
  const int i = uav_index < 0 ? 0 : uav_index % int{kDronePalette.size()};
  return kDronePalette[static_cast<size_t>(i)].rgb;
}

// How often the palette has wrapped for drone `uav_index`: 0 for the first
// eight drones (solid routes), 1 for the next eight (dashed), ...
inline int PaletteCycle(int uav_index) {
  return uav_index < 0 ? 0 : uav_index / int{kDronePalette.size()};
}

}  // namespace vantage::report
