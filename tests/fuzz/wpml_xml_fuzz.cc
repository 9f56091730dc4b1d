// The waylines.wpml XML inside a DJI KMZ. fuzz_dji_wpml feeds whole KMZ
// bytes, where libzip's CRC checks stop nearly every mutation before the
// XML reader; this target reaches the XML reader of ReadDjiWpml directly.

#include "core/mission/formats/dji_wpml.h"
#include "tests/fuzz/fuzz_input.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  (void)vantage::mission::formats::ReadWaylinesWpml(
      vantage::fuzz::AsText(data, size));
  return 0;
}
