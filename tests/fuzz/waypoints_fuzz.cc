// Waypoint scenes (SCENE_KIND_WAYPOINTS) in every WaypointFormat: what
// server/scene_ingest.cc WaypointStats calls. One source, one target per
// format; VANTAGE_FUZZ_FORMAT names it ("csv", "geojson", "qgc-plan",
// "mavlink-wpl", "dji-wpml", "litchi-csv", "kml").

#include "core/io/waypoints_io.h"
#include "core/mission/formats/import.h"
#include "tests/fuzz/fuzz_input.h"

#ifndef VANTAGE_FUZZ_FORMAT
#error "VANTAGE_FUZZ_FORMAT must name a waypoint format"
#endif

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  static const vantage::io::WaypointFormat format =
      *vantage::io::ParseWaypointFormat(VANTAGE_FUZZ_FORMAT);
  const std::string& path = vantage::fuzz::WriteScratch(data, size, ".wp");
  (void)vantage::mission::formats::ReadSceneWaypointsFile(path, format);
  return 0;
}
