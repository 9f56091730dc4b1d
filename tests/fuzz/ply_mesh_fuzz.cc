// PLY meshes (SCENE_KIND_MESH "ply"): server/scene_ingest.cc MeshStats.

#include "core/pcl_adapter/pcl_io.h"
#include "tests/fuzz/fuzz_input.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  const std::string& path = vantage::fuzz::WriteScratch(data, size, ".ply");
  (void)vantage::pcl_adapter::ReadMeshFile(path);
  return 0;
}
