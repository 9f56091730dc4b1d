// OBJ meshes (SCENE_KIND_MESH "obj"): server/scene_ingest.cc ObjStats.

#include "core/io/obj_reader.h"
#include "tests/fuzz/fuzz_input.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  const std::string& path = vantage::fuzz::WriteScratch(data, size, ".obj");
  (void)vantage::io::ReadObjFile(path);
  return 0;
}
