// Format inference of an upload (server/scene_ingest.cc InferFormat): the
// client's file name and the payload's first 512 bytes. The first input
// byte is the file name's length (at most 255), the name follows, the rest
// is the head.

#include <algorithm>

#include "core/io/scene_format.h"
#include "tests/fuzz/fuzz_input.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  if (size == 0) return 0;
  const size_t name_len = std::min<size_t>(data[0], size - 1);
  const std::string_view name = vantage::fuzz::AsText(data + 1, name_len);
  std::string_view head =
      vantage::fuzz::AsText(data + 1 + name_len, size - 1 - name_len);
  head = head.substr(0, 512);
  (void)vantage::io::InferSceneFormat(name, head);
  (void)vantage::io::InferCameraPoseFormat(name, head);
  return 0;
}
