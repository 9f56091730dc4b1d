// Camera-pose uploads (SCENE_KIND_CAMERAS "csv"/"txt"):
// server/scene_ingest.cc CameraStats.

#include "core/io/camera_poses.h"
#include "tests/fuzz/fuzz_input.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  const std::string& path = vantage::fuzz::WriteScratch(data, size, ".csv");
  (void)vantage::io::ReadCameraPosesFile(path);
  return 0;
}
