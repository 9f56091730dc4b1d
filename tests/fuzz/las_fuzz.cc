// LAS and LAZ point clouds (SCENE_KIND_POINT_CLOUD "las"/"laz"): what
// server/scene_ingest.cc LasStats does, streaming every batch. The LAZ
// decoder (core/io/laz_decoder.cc) is reached through the same reader.

#include <vector>

#include "core/io/las_reader.h"
#include "tests/fuzz/fuzz_input.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  const std::string& path = vantage::fuzz::WriteScratch(data, size, ".las");
  auto reader = vantage::io::LasReader::Open(path);
  if (!reader.ok()) return 0;
  std::vector<vantage::io::LasPoint> batch;
  while (true) {
    batch.clear();
    // A small batch so that several batches (and LAZ chunks) are read
    // from small inputs.
    const auto got = (*reader)->ReadBatch(256, &batch);
    if (!got.ok() || *got == 0) break;
  }
  return 0;
}
