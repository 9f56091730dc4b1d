// CityJSON and CityJSONSeq uploads (SCENE_KIND_CITY_MODEL): the reader
// server/scene_ingest.cc CityStats calls, on the bytes as a file. One
// source, two targets (fuzz_cityjson, fuzz_cityjsonseq): the reader tells
// the two apart by the content; the targets differ in their seeds.

#include "core/io/cityjson_reader.h"
#include "tests/fuzz/fuzz_input.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  const std::string& path =
      vantage::fuzz::WriteScratch(data, size, ".city.json");
  (void)vantage::io::ReadCityJsonFile(path);
  return 0;
}
