#include "core/io/las_reader.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <fstream>
#include <map>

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
  return std::string((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
}

TEST(LasReader, ReadsAhn3CropWithItsClassCounts) {
  auto r = LasReader::Open(SharedData("ahn3-delft/ahn3_crop_84880_447480_100m.las"));
  ASSERT_OK(r);
  const LasHeader& h = (*r)->header();
  EXPECT_EQ(h.version_minor, 2);
  EXPECT_EQ(h.point_format, 1);
  EXPECT_EQ(h.point_count, 99005u);
  std::map<int, int> classes;
  std::vector<LasPoint> batch;
  size_t total = 0;
  while (true) {
    batch.clear();
    auto n = (*r)->ReadBatch(10000, &batch);
    ASSERT_OK(n);
    if (*n == 0) break;
    total += *n;
    for (const auto& p : batch) {
      ++classes[p.classification];
      // Every point lies inside the header's box.
      ASSERT_GE(p.position.x(), h.min.x() - 1e-6);
      ASSERT_LE(p.position.x(), h.max.x() + 1e-6);
      ASSERT_GE(p.position.z(), h.min.z() - 1e-6);
      ASSERT_LE(p.position.z(), h.max.z() + 1e-6);
    }
  }
  EXPECT_EQ(total, 99005u);
  EXPECT_EQ(classes[1], 25536);
  EXPECT_EQ(classes[2], 39537);
  EXPECT_EQ(classes[6], 33932);
  EXPECT_NEAR(h.min.x(), 84880, 1.0);
  EXPECT_NEAR(h.min.y(), 447480, 1.0);
}

TEST(LasReader, ReadsEveryShippedFormat) {
  struct Case {
    const char* file;
    int format;
    int minor;
  };
  for (const Case& c : {Case{"las-formats/sample_c.las", 3, 2}, Case{"las-formats/simple1_4.las", 7, 4},
                        Case{"las-formats/vegetation_1_3.las", -1, 3},
                        Case{"las-formats/warsaw_small.las", 3, -1},
                        Case{"las-formats/autzen-thin.las", 3, -1},
                        Case{"las-formats/1.2-with-color.las", 3, 2}}) {
    auto r = LasReader::Open(SharedData(c.file));
    ASSERT_OK(r) << c.file;
    if (c.format >= 0) {
      EXPECT_EQ((*r)->header().point_format, c.format) << c.file;
    }
    if (c.minor >= 0) {
      EXPECT_EQ((*r)->header().version_minor, c.minor) << c.file;
    }
    auto cloud = ReadLasFile(SharedData(c.file));
    ASSERT_OK(cloud) << c.file;
    EXPECT_EQ(cloud->size(), (*r)->header().point_count) << c.file;
  }
  auto sample = ReadLasFile(SharedData("las-formats/sample_c.las"));
  EXPECT_EQ(sample->size(), 14408u);
}

TEST(ReadLasFile, FiltersByClass) {
  auto b = ReadLasFile(SharedData("ahn3-delft/ahn3_crop_84880_447480_100m.las"), {6});
  ASSERT_OK(b);
  EXPECT_EQ(b->size(), 33932u);
  for (const uint8_t c : b->classification) EXPECT_EQ(c, 6);
}

class MalformedLas : public ::testing::Test {
 protected:
  std::string Write(const std::string& bytes) {
    const std::string p = dir_.File("x.las");
    std::ofstream(p, std::ios::binary) << bytes;
    return p;
  }
  std::string good_ = Bytes(SharedData("las-formats/sample_c.las"));
  TempDir dir_;
};

TEST_F(MalformedLas, RejectsNonLas) {
  EXPECT_THAT(LasReader::Open(Write("hello world")),
              StatusIs(absl::StatusCode::kInvalidArgument, HasSubstr("not a LAS file")));
  EXPECT_THAT(LasReader::Open(Write("")), StatusIs(absl::StatusCode::kInvalidArgument, HasSubstr("LASF")));
}

TEST_F(MalformedLas, RejectsTruncatedPointData) {
  EXPECT_THAT(LasReader::Open(Write(good_.substr(0, good_.size() - 100))),
              StatusIs(absl::StatusCode::kInvalidArgument, HasSubstr("truncated LAS file")));
}

TEST_F(MalformedLas, RefusesLazWithAClearMessage) {
  std::string laz = good_;
  laz[104] = static_cast<char>(laz[104] | 0x80);
  EXPECT_THAT(LasReader::Open(Write(laz)),
              StatusIs(absl::StatusCode::kInvalidArgument, HasSubstr("decompress it first")));
}

TEST_F(MalformedLas, RejectsUnknownVersionAndFormat) {
  std::string v = good_;
  v[24] = 2;
  EXPECT_THAT(LasReader::Open(Write(v)), StatusIs(absl::StatusCode::kInvalidArgument, HasSubstr("version 2.")));
  std::string f = good_;
  f[104] = 5;
  EXPECT_THAT(LasReader::Open(Write(f)), StatusIs(absl::StatusCode::kInvalidArgument, HasSubstr("point format 5")));
  std::string len = good_;
  len[105] = 10;
  len[106] = 0;
  EXPECT_THAT(LasReader::Open(Write(len)), StatusIs(absl::StatusCode::kInvalidArgument, HasSubstr("shorter")));
}

TEST_F(MalformedLas, RejectsZeroScale) {
  std::string z = good_;
  std::memset(z.data() + 131, 0, 8);
  EXPECT_THAT(LasReader::Open(Write(z)), StatusIs(absl::StatusCode::kInvalidArgument, HasSubstr("scale")));
}

TEST(LasReader, MissingFileIsNotFound) {
  EXPECT_THAT(LasReader::Open("/nonexistent.las"), StatusIs(absl::StatusCode::kNotFound, ::testing::_));
}

}  // namespace
}  // namespace vantage::io
