#include "core/io/laz_decoder.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <chrono>
#include <cstring>
#include <fstream>
#include <random>

#include "core/io/las_reader.h"
#include "tests/core/io/address_space_limit.h"
#include "tests/support/status_matchers.h"
#include "tests/support/temp_dir.h"

namespace vantage::io {
namespace {

using ::testing::HasSubstr;
using ::vantage::testing::SharedData;
using ::vantage::testing::StatusIs;
using ::vantage::testing::TempDir;

std::string Bytes(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  return std::string((std::istreambuf_iterator<char>(in)),
                     std::istreambuf_iterator<char>());
}

// Every raw point record of a LAS or LAZ file, through LasReader.
absl::StatusOr<std::vector<char>> AllRecords(const std::string& path,
                                             size_t batch = 1000) {
  auto r = LasReader::Open(path);
  if (!r.ok()) return r.status();
  std::vector<char> all, part;
  while (true) {
    auto n = (*r)->ReadRecords(batch, &part);
    if (!n.ok()) return n.status();
    if (*n == 0) break;
    all.insert(all.end(), part.begin(), part.end());
  }
  return all;
}

// The twin's point records straight from its bytes (an oracle that does not
// go through the reader).
std::vector<char> RawLasRecords(const std::string& path) {
  const std::string b = Bytes(path);
  uint32_t offset;
  std::memcpy(&offset, b.data() + 96, 4);
  uint16_t rl;
  std::memcpy(&rl, b.data() + 105, 2);
  uint64_t count = 0;
  uint32_t legacy;
  std::memcpy(&legacy, b.data() + 107, 4);
  count = legacy;
  if (b[25] >= 4) {
    uint64_t c64;
    std::memcpy(&c64, b.data() + 247, 8);
    if (c64) count = c64;
  }
  return std::vector<char>(b.begin() + offset, b.begin() + offset + count * rl);
}

struct Twin {
  const char* laz;
  const char* las;
  int format;
};
const Twin kTwins[] = {
    {"las-formats/simple.laz", "las-formats/simple.las", 3},
    {"las-formats/1_4_w_evlr.laz", "las-formats/1_4_w_evlr.las", 6},
};

TEST(LazDecoder, TwinsDecodeToTheSameRecordsBitForBit) {
  for (const Twin& t : kTwins) {
    auto laz = LasReader::Open(SharedData(t.laz));
    ASSERT_OK(laz) << t.laz;
    EXPECT_TRUE((*laz)->header().compressed);
    EXPECT_EQ((*laz)->header().point_format, t.format);
    const std::vector<char> want = RawLasRecords(SharedData(t.las));
    ASSERT_FALSE(want.empty());
    // Several batch sizes, so batches straddle chunk boundaries.
    for (const size_t batch : {size_t{1}, size_t{7}, size_t{1000}, size_t{1} << 20}) {
      auto got = AllRecords(SharedData(t.laz), batch);
      ASSERT_OK(got) << t.laz;
      ASSERT_EQ(got->size(), want.size()) << t.laz;
      size_t first_diff = 0;
      while (first_diff < want.size() && (*got)[first_diff] == want[first_diff])
        ++first_diff;
      EXPECT_EQ(first_diff, want.size())
          << t.laz << ": first differing byte " << first_diff << " (record "
          << first_diff / (*laz)->header().record_length << ")";
    }
  }
}

TEST(LazDecoder, ReadLasFileGivesTheTwinsCloud) {
  for (const Twin& t : kTwins) {
    auto a = ReadLasFile(SharedData(t.laz));
    auto b = ReadLasFile(SharedData(t.las));
    ASSERT_OK(a);
    ASSERT_OK(b);
    ASSERT_EQ(a->size(), b->size());
    EXPECT_EQ(a->classification, b->classification);
    for (size_t i = 0; i < a->size(); ++i) {
      ASSERT_EQ(a->points[i], b->points[i]) << t.laz << " point " << i;
    }
  }
}

}  // namespace
}  // namespace vantage::io
