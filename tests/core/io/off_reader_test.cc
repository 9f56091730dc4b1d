#include "core/io/off_reader.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <fstream>
#include <random>
#include <sstream>

#include "tests/core/io/address_space_limit.h"
#include "tests/support/status_matchers.h"
#include "tests/support/temp_dir.h"

namespace vantage::io {
namespace {

using ::testing::HasSubstr;
using ::vantage::testing::StatusIs;
using ::vantage::testing::TempDir;

absl::StatusOr<geometry::TriangleMesh> Parse(const std::string& s) {
  std::istringstream in(s);
  return ReadOff(in);
}

constexpr char kCube[] =
    "OFF\n# a unit cube\n8 6 12\n"
    "0 0 0\n1 0 0\n1 1 0\n0 1 0\n0 0 1\n1 0 1\n1 1 1\n0 1 1\n"
    "4 0 3 2 1\n4 4 5 6 7\n4 0 1 5 4\n4 1 2 6 5\n4 2 3 7 6\n4 3 0 4 7\n";

TEST(ReadOff, FanTriangulatesQuadsKeepingTheWinding) {
  auto m = Parse(kCube);
  ASSERT_OK(m);
  EXPECT_EQ(m->vertices.size(), 8u);
  ASSERT_EQ(m->triangles.size(), 12u);
  EXPECT_EQ(m->triangles[0], Eigen::Vector3i(0, 3, 2));
  EXPECT_EQ(m->triangles[1], Eigen::Vector3i(0, 2, 1));
  // The bottom face 0 3 2 1 is counter-clockwise seen from below.
  EXPECT_LT(m->Normal(0).z(), -0.99);
}

TEST(ReadOff, ReadsCountsOnTheHeaderLineColoursNormalsAndComments) {
  auto coff = Parse(
      "COFF 3 1 0\n0 0 0 255 0 0 255\n1 0 0 0 255 0 255 # red\n"
      "0 1 0 0 0 255 255\n\n3 0 1 2 0.5 0.5 0.5\n");
  ASSERT_OK(coff);
  EXPECT_EQ(coff->vertices[1], Eigen::Vector3d(1, 0, 0));
  EXPECT_EQ(coff->triangles.size(), 1u);
  auto noff = Parse(
      "NOFF\n3 1\n0 0 0 0 0 1\n2 0 0 0 0 1\n0 2 0 0 0 1\n"
      "3 0 1 2\n");
  ASSERT_OK(noff);
  EXPECT_EQ(noff->vertices[2], Eigen::Vector3d(0, 2, 0));
  // A Windows line end and data after the declared records.
  auto crlf = Parse(
      "OFF\r\n3 1 0\r\n0 0 0\r\n1 0 0\r\n0 1 0\r\n3 0 1 2\r\n"
      "3 0 1 2\r\n");
  ASSERT_OK(crlf);
  EXPECT_EQ(crlf->triangles.size(), 1u);
}

TEST(ReadOff, RejectsMalformedInput) {
  const auto bad = [](const std::string& s, const std::string& what) {
    EXPECT_THAT(Parse(s),
                StatusIs(absl::StatusCode::kInvalidArgument, HasSubstr(what)))
        << s;
  };
  bad("", "empty");
  bad("PLY\n3 1 0\n", "not an OFF file");
  bad("4OFF\n3 1 0\n", "not an OFF file");
  bad("OFF BINARY\n", "binary OFF");
  bad("OFF\n", "before its counts");
  bad("OFF\nthree 1 0\n", "expected the counts");
  bad("OFF\n-3 1 0\n", "expected the counts");
  bad("OFF\n3\n", "expected the counts");
  bad("OFF\n3 0 0\n0 0 0\n1 0 0\n0 1 0\n", "no faces");
  bad("OFF\n3 1 0\n0 0 0\n1 0 nan\n0 1 0\n3 0 1 2\n", "line 4: 'nan'");
  bad("OFF\n3 1 0\n0 0 0\n1 0 1e999\n0 1 0\n3 0 1 2\n", "finite");
  bad("OFF\n3 1 0\n0 0 0\n1 0\n0 1 0\n3 0 1 2\n", "x y z");
  bad("OFF\n3 1 0\n0 0 0\n1 0 0\n0 1 0\n3 0 1 3\n", "'3' out of range");
  bad("OFF\n3 1 0\n0 0 0\n1 0 0\n0 1 0\n3 0 -1 2\n", "'-1' out of range");
  bad("OFF\n3 1 0\n0 0 0\n1 0 0\n0 1 0\n3 0 1 99999999999999999999\n",
      "out of range");
  bad("OFF\n3 1 0\n0 0 0\n1 0 0\n0 1 0\n2 0 1\n", "n >= 3");
  bad("OFF\n3 1 0\n0 0 0\n1 0 0\n0 1 0\n5 0 1 2\n", "n indices");
  bad("OFF\n3 1 0\n0 0 0\n1 0 0\n0 1 0\n4294967299 0 1 2\n", "n indices");
}

TEST(ReadOff, RejectsTruncatedFilesAtEveryLength) {
  const std::string cube = kCube;
  for (size_t n = 0; n + 1 < cube.size(); ++n) {
    const auto m = Parse(cube.substr(0, n));
    // Every cut leaves a short record or missing ones: an error, never a
    // crash or a silently smaller mesh.
    EXPECT_FALSE(m.ok()) << "prefix of " << n << " bytes";
  }
}

TEST(ReadOff, RefusesCountsTheDataCannotHold) {
  // Counts checked against the stream's size before anything is reserved.
  EXPECT_THAT(Parse("OFF\n1000000 1 0\n0 0 0\n"),
              StatusIs(absl::StatusCode::kInvalidArgument,
                       HasSubstr("declares 1000000 vertices and 1 faces")));
  // Counts that overflow 64 bits, or exceed the int indices.
  EXPECT_THAT(Parse("OFF\n99999999999999999999 1 0\n"),
              StatusIs(absl::StatusCode::kInvalidArgument,
                       HasSubstr("expected the counts")));
  EXPECT_THAT(
      Parse("OFF\n3 9223372036854775807 0\n"),
      StatusIs(absl::StatusCode::kResourceExhausted, HasSubstr("faces")));
  OffOptions o;
  o.max_triangles = 1;
  std::istringstream quad(
      "OFF\n4 1 0\n0 0 0\n1 0 0\n1 1 0\n0 1 0\n4 0 1 2 3\n");
  EXPECT_THAT(ReadOff(quad, o), StatusIs(absl::StatusCode::kResourceExhausted,
                                         HasSubstr("more than 1 triangles")));
}

// 11- and 439-byte files declaring a billion-element mesh are refused in a
// child whose address space is capped: no reservation from the header.
TEST(ReadOff, SmallHostileFilesNeitherHangNorAllocate) {
  TempDir dir;
  const std::string tiny = dir.File("tiny.off");
  std::ofstream(tiny, std::ios::binary) << "OFF 99 9 9\n";  // 11 bytes
  ASSERT_EQ(std::filesystem::file_size(tiny), 11u);
  std::string body = "OFF\n20000000 100000000 0\n";
  while (body.size() < 439) body += "1 2 3\n";
  body.resize(439);
  const std::string big = dir.File("big.off");
  std::ofstream(big, std::ios::binary) << body;
  GTEST_FLAG_SET(death_test_style, "threadsafe");
  for (const std::string& p : {tiny, big}) {
    EXPECT_EXIT(
        {
          ::vantage::testing::ExitRefusedQuickly(
              [&] { return ReadOffFile(p).status(); });
        },
        ::testing::ExitedWithCode(0), "need at least");
  }
}

TEST(ReadOff, SurvivesBitFlips) {
  std::mt19937 rng(7);
  const std::string cube = kCube;
  int ok = 0;
  for (int trial = 0; trial < 2000; ++trial) {
    std::string s = cube;
    for (int k = 0; k < 3; ++k) {
      const size_t at = rng() % s.size();
      s[at] = static_cast<char>(s[at] ^ (1 << (rng() % 8)));
    }
    const auto m = Parse(s);
    if (!m.ok()) continue;
    ++ok;
    for (const auto& t : m->triangles) {
      for (int k = 0; k < 3; ++k) {
        ASSERT_GE(t[k], 0);
        ASSERT_LT(static_cast<size_t>(t[k]), m->vertices.size());
      }
    }
  }
  EXPECT_GT(ok, 0);  // some flips only touch a coordinate or a comment
}

TEST(ReadOffFile, MissingFileIsNotFound) {
  EXPECT_THAT(ReadOffFile("/nonexistent/x.off"),
              StatusIs(absl::StatusCode::kNotFound, HasSubstr("cannot open")));
}

}  // namespace
}  // namespace vantage::io
