// PLY and PCD point clouds (SCENE_KIND_POINT_CLOUD "ply"/"pcd") through
// PCL: server/scene_ingest.cc IngestScene. VANTAGE_FUZZ_FORMAT is "ply" or
// "pcd".

#include "core/pcl_adapter/pcl_io.h"
#include "tests/fuzz/fuzz_input.h"

#ifndef VANTAGE_FUZZ_FORMAT
#error "VANTAGE_FUZZ_FORMAT must be ply or pcd"
#endif

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  const std::string& path =
      vantage::fuzz::WriteScratch(data, size, "." VANTAGE_FUZZ_FORMAT);
  (void)vantage::pcl_adapter::ReadPointCloudFile(path, VANTAGE_FUZZ_FORMAT);
  return 0;
}
