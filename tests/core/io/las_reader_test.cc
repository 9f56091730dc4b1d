#include "core/io/las_reader.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <algorithm>
#include <chrono>
#include <cstring>
#include <fstream>
#include <map>

#include "tests/core/io/address_space_limit.h"
#include "tests/support/las_vlr.h"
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

TEST(LasReader, ReadsAhn3CropWithItsClassCounts) {
  auto r =
      LasReader::Open(SharedData("ahn3-delft/ahn3_crop_84880_447480_100m.las"));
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
  for (const Case& c : {Case{"las-formats/sample_c.las", 3, 2},
                        Case{"las-formats/simple1_4.las", 7, 4},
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
  auto b = ReadLasFile(SharedData("ahn3-delft/ahn3_crop_84880_447480_100m.las"),
                       {6});
  ASSERT_OK(b);
  EXPECT_EQ(b->size(), 33932u);
  for (const uint8_t c : b->classification) EXPECT_EQ(c, 6);
}

// A district tile reads its crop while streaming (docs/district.md): the
// same points, classes and order as reading everything and cropping.
TEST(ReadLasFileInBox, KeepsThePointsInTheClosedBoxInFileOrder) {
  const std::string path =
      SharedData("ahn3-delft/ahn3_crop_84880_447480_100m.las");
  auto all = ReadLasFile(path);
  ASSERT_OK(all);
  // The middle quarter of the cloud's plan box, its west edge moved onto
  // a point (the box is closed).
  Eigen::Vector2d lo = all->points[0].head<2>(), hi = lo;
  for (const auto& p : all->points) {
    lo = lo.cwiseMin(p.head<2>());
    hi = hi.cwiseMax(p.head<2>());
  }
  const Eigen::Vector2d ext = hi - lo;
  lo += 0.25 * ext;
  hi -= 0.25 * ext;
  double west = hi.x();
  for (const auto& p : all->points) {
    if ((p.head<2>().array() > lo.array()).all() &&
        (p.head<2>().array() < hi.array()).all())
      west = std::min(west, p.x());
  }
  lo.x() = west;
  auto box = ReadLasFileInBox(path, lo, hi);
  ASSERT_OK(box);
  std::vector<size_t> expected;
  for (size_t i = 0; i < all->size(); ++i) {
    const Eigen::Vector3d& p = all->points[i];
    if (p.x() >= lo.x() && p.y() >= lo.y() && p.x() <= hi.x() &&
        p.y() <= hi.y())
      expected.push_back(i);
  }
  ASSERT_GT(expected.size(), 1000u);
  ASSERT_LT(expected.size(), all->size() / 2);
  ASSERT_EQ(box->size(), expected.size());
  for (size_t k = 0; k < expected.size(); ++k) {
    EXPECT_EQ(box->points[k], all->points[expected[k]]) << k;
    EXPECT_EQ(box->classification[k], all->classification[expected[k]]) << k;
  }
  // An empty box reads nothing; a missing file is an error.
  auto none = ReadLasFileInBox(path, {0, 0}, {1, 1});
  ASSERT_OK(none);
  EXPECT_EQ(none->size(), 0u);
  EXPECT_FALSE(ReadLasFileInBox(path + ".missing", lo, hi).ok());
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
              StatusIs(absl::StatusCode::kInvalidArgument,
                       HasSubstr("not a LAS file")));
  EXPECT_THAT(LasReader::Open(Write("")),
              StatusIs(absl::StatusCode::kInvalidArgument, HasSubstr("LASF")));
}

TEST_F(MalformedLas, RejectsTruncatedPointData) {
  EXPECT_THAT(LasReader::Open(Write(good_.substr(0, good_.size() - 100))),
              StatusIs(absl::StatusCode::kInvalidArgument,
                       HasSubstr("truncated LAS file")));
}

TEST_F(MalformedLas, BoxReaderRejectsTruncatedAndBitFlippedFiles) {
  const Eigen::Vector2d lo(-1e9, -1e9), hi(1e9, 1e9);
  EXPECT_THAT(
      ReadLasFileInBox(Write(good_.substr(0, good_.size() - 100)), lo, hi),
      StatusIs(absl::StatusCode::kInvalidArgument,
               HasSubstr("truncated LAS file")));
  // Bit flips in the header: an error or a cloud, never a crash.
  for (size_t byte = 0; byte < 227 && byte < good_.size(); ++byte) {
    std::string bad = good_;
    bad[byte] = static_cast<char>(bad[byte] ^ 0x10);
    (void)ReadLasFileInBox(Write(bad), lo, hi);
  }
}

TEST_F(MalformedLas, RefusesTheLazBitWithoutALaszipVlr) {
  // LAZ is read (laz_decoder_test.cc); the compression bit on a file that
  // has no laszip VLR is refused, not read as raw points.
  std::string laz = good_;
  laz[104] = static_cast<char>(laz[104] | 0x80);
  EXPECT_THAT(LasReader::Open(Write(laz)),
              StatusIs(absl::StatusCode::kInvalidArgument,
                       HasSubstr("without a 'laszip encoded' VLR")));
}

TEST_F(MalformedLas, RejectsTruncatedEvlrs) {
  // LAS 1.4 with one EVLR after the points: cut inside it.
  const std::string b = Bytes(SharedData("las-formats/1_4_w_evlr.las"));
  uint64_t evlr_at;
  std::memcpy(&evlr_at, b.data() + 235, 8);
  ASSERT_LT(evlr_at + 60, b.size());
  EXPECT_THAT(
      LasReader::Open(Write(b.substr(0, b.size() - 1))),
      StatusIs(absl::StatusCode::kInvalidArgument, HasSubstr("EVLR 0")));
  EXPECT_THAT(
      LasReader::Open(Write(b.substr(0, evlr_at + 30))),
      StatusIs(absl::StatusCode::kInvalidArgument, HasSubstr("EVLR 0")));
  ASSERT_OK(LasReader::Open(Write(b)));
}

TEST_F(MalformedLas, RejectsUnknownVersionAndFormat) {
  std::string v = good_;
  v[24] = 2;
  EXPECT_THAT(
      LasReader::Open(Write(v)),
      StatusIs(absl::StatusCode::kInvalidArgument, HasSubstr("version 2.")));
  std::string f = good_;
  f[104] = 5;
  EXPECT_THAT(LasReader::Open(Write(f)),
              StatusIs(absl::StatusCode::kInvalidArgument,
                       HasSubstr("point format 5")));
  std::string len = good_;
  len[105] = 10;
  len[106] = 0;
  EXPECT_THAT(
      LasReader::Open(Write(len)),
      StatusIs(absl::StatusCode::kInvalidArgument, HasSubstr("shorter")));
}

TEST_F(MalformedLas, RejectsZeroScale) {
  std::string z = good_;
  std::memset(z.data() + 131, 0, 8);
  EXPECT_THAT(LasReader::Open(Write(z)),
              StatusIs(absl::StatusCode::kInvalidArgument, HasSubstr("scale")));
}

// A LAS 1.4 file built byte by byte: a 375-byte header (point format 6,
// `record_length`-byte records, 64-bit point count `count`), no VLRs, then
// `body_bytes` zero bytes of point data.
std::string Las14(uint64_t count, uint16_t record_length, size_t body_bytes,
                  double scale = 0.01) {
  std::string h(375, '\0');
  std::memcpy(h.data(), "LASF", 4);
  h[24] = 1;
  h[25] = 4;
  const auto put = [&h](size_t at, auto v) {
    std::memcpy(h.data() + at, &v, sizeof(v));
  };
  put(94, uint16_t{375});   // header size
  put(96, uint32_t{375});   // offset to point data
  put(100, uint32_t{0});    // number of VLRs
  h[104] = 6;               // point format
  put(105, record_length);  // point record length
  for (int i = 0; i < 3; ++i) put(131 + 8 * i, scale);
  put(247, count);  // 64-bit number of point records
  return h + std::string(body_bytes, '\0');
}

TEST_F(MalformedLas, RejectsPointCountWhoseSizeWrapsAround) {
  // 2^59 + 2 records of 32 bytes is 2^64 + 64 bytes: the product wraps to
  // 64, and 375 + 64 = 439 is exactly the file size.
  const std::string bytes = Las14((uint64_t{1} << 59) + 2, 32, 64);
  ASSERT_EQ(bytes.size(), 439u);
  const std::string path = Write(bytes);
  EXPECT_THAT(LasReader::Open(path),
              StatusIs(absl::StatusCode::kInvalidArgument,
                       HasSubstr("576460752303423490 points")));
  // And it is refused before anything is allocated for the points: the
  // child may map at most 64 MiB more than it has. "threadsafe" re-executes
  // the test binary for the child: other tests leave Embree/TBB threads
  // behind, and a plain fork() of a threaded process may deadlock.
  GTEST_FLAG_SET(death_test_style, "threadsafe");
  EXPECT_EXIT(
      {
        ::vantage::testing::ExitRefusedQuickly(
            [&] { return ReadLasFile(path).status(); });
      },
      ::testing::ExitedWithCode(0), "INVALID_ARGUMENT");
}

TEST_F(MalformedLas, RejectsHeaderFieldsBeyondTheFile) {
  // Offset to point data past the end of the file.
  std::string off = Las14(2, 32, 64);
  const uint32_t far = 1u << 30;
  std::memcpy(off.data() + 96, &far, 4);
  EXPECT_THAT(LasReader::Open(Write(off)),
              StatusIs(absl::StatusCode::kInvalidArgument,
                       HasSubstr("offset to point data")));
  // Header size larger than the file.
  std::string hs = Las14(0, 32, 0);
  const uint16_t big = 60000;
  std::memcpy(hs.data() + 94, &big, 2);
  std::memcpy(hs.data() + 96, &far, 4);
  EXPECT_THAT(
      LasReader::Open(Write(hs)),
      StatusIs(absl::StatusCode::kInvalidArgument, HasSubstr("header size")));
  // A VLR whose length runs past the start of the point data.
  std::string vlr = Las14(1, 32, 0);
  std::string rec(54, '\0');
  std::memcpy(rec.data() + 2, "LASF_Projection", 15);
  const uint16_t id = 34735, len = 60000;
  std::memcpy(rec.data() + 18, &id, 2);
  std::memcpy(rec.data() + 20, &len, 2);
  vlr += rec + std::string(32, '\0');
  const uint32_t n_vlrs = 1, offset = 375 + 54;
  std::memcpy(vlr.data() + 100, &n_vlrs, 4);
  std::memcpy(vlr.data() + 96, &offset, 4);
  EXPECT_THAT(LasReader::Open(Write(vlr)),
              StatusIs(absl::StatusCode::kInvalidArgument, HasSubstr("VLR 0")));
  // More VLRs declared than fit before the point data.
  std::string many = Las14(1, 32, 32);
  const uint32_t lots = 1000000;
  std::memcpy(many.data() + 100, &lots, 4);
  EXPECT_THAT(LasReader::Open(Write(many)),
              StatusIs(absl::StatusCode::kInvalidArgument, HasSubstr("VLR")));
}

TEST_F(MalformedLas, RejectsScaleThatMakesCoordinatesInfinite) {
  // int32 * 1e300 overflows a double for any |x| > ~1.8e8.
  std::string inf = Las14(1, 32, 32, 1e300);
  const int32_t x = 2000000000;
  std::memcpy(inf.data() + 375, &x, 4);
  EXPECT_THAT(
      LasReader::Open(Write(inf)),
      StatusIs(absl::StatusCode::kInvalidArgument, HasSubstr("non-finite")));
}

TEST_F(MalformedLas, AcceptsTheByteBuiltFileWhenItIsHonest) {
  // The same builder with a true count: the checks above are not what
  // rejected those files.
  auto cloud = ReadLasFile(Write(Las14(2, 32, 64)));
  ASSERT_OK(cloud);
  EXPECT_EQ(cloud->size(), 2u);
}

TEST(LasReader, MissingFileIsNotFound) {
  EXPECT_THAT(LasReader::Open("/nonexistent.las"),
              StatusIs(absl::StatusCode::kNotFound, ::testing::_));
}

// The OGC WKT VLR's text is kept (LAS 1.4 R15 section 2.5) so that the
// upload can compare it with the declared CRS.
TEST(LasReader, CapturesTheWktVlrText) {
  auto nm = LasReader::Open(SharedData("las-formats/1_4_w_evlr.las"));
  ASSERT_OK(nm);
  EXPECT_TRUE((*nm)->header().has_wkt);
  EXPECT_THAT((*nm)->header().wkt,
              ::testing::StartsWith(
                  R"w(PROJCS["NAD83(HARN) / New Mexico Central (ftUS)")w"));
  EXPECT_THAT((*nm)->header().wkt, ::testing::EndsWith("]"));  // no NULs
  // Files without a CRS record have none.
  auto ahn =
      LasReader::Open(SharedData("ahn3-delft/ahn3_crop_84880_447480_100m.las"));
  ASSERT_OK(ahn);
  EXPECT_FALSE((*ahn)->header().has_wkt);
  EXPECT_EQ((*ahn)->header().wkt, "");
  EXPECT_FALSE((*ahn)->header().epsg.has_value());
}

TEST(LasReader, StripsWktPaddingAndKeepsPointsInPlace) {
  TempDir dir;
  const std::string plain = Bytes(SharedData("las-formats/autzen-thin.las"));
  const std::string path = dir.File("autzen-wkt.las");
  std::ofstream(path, std::ios::binary)
      << ::vantage::testing::WithProjectionVlr(
             plain, 2112,
             std::string(" ") + ::vantage::testing::kEsriOregonLambertFt +
                 std::string(7, '\0'));
  auto r = LasReader::Open(path);
  ASSERT_OK(r);
  EXPECT_EQ((*r)->header().wkt, ::vantage::testing::kEsriOregonLambertFt);
  auto with = ReadLasFile(path);
  auto without = ReadLasFile(SharedData("las-formats/autzen-thin.las"));
  ASSERT_OK(with);
  ASSERT_OK(without);
  ASSERT_EQ(with->size(), without->size());
  EXPECT_EQ(with->points.front(), without->points.front());
  EXPECT_EQ(with->points.back(), without->points.back());
}

TEST_F(MalformedLas, RejectsAWktVlrRunningPastThePoints) {
  // A bit flip in the WKT record's length field.
  std::string wkt =
      ::vantage::testing::WithProjectionVlr(good_, 2112, "PROJCS[\"x\"]");
  uint16_t header_size = 0;
  std::memcpy(&header_size, good_.data() + 94, 2);
  wkt[header_size + 21] = static_cast<char>(0xF0);  // high byte of length
  EXPECT_THAT(LasReader::Open(Write(wkt)),
              StatusIs(absl::StatusCode::kInvalidArgument, HasSubstr("VLR 0")));
}

}  // namespace
}  // namespace vantage::io
