// OFF meshes (SCENE_KIND_MESH "off"): server/scene_ingest.cc MeshStats.

#include "core/io/off_reader.h"
#include "tests/fuzz/fuzz_input.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  const std::string& path = vantage::fuzz::WriteScratch(data, size, ".off");
  (void)vantage::io::ReadOffFile(path);
  return 0;
}
