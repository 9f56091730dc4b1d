#include "core/pcl_adapter/pcl_io.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <chrono>
#include <cstring>
#include <fstream>
#include <limits>
#include <random>

#include "tests/core/io/address_space_limit.h"
#include "tests/support/status_matchers.h"
#include "tests/support/temp_dir.h"

namespace vantage::pcl_adapter {
namespace {

using ::testing::HasSubstr;
using ::vantage::testing::StatusIs;
using ::vantage::testing::TempDir;

std::string Write(const TempDir& dir, const std::string& name,
                  const std::string& bytes) {
  const std::string p = dir.File(name);
  std::ofstream(p, std::ios::binary) << bytes;
  return p;
}

// Reads `path` in a child that may map at most 64 MiB more than it has, so
// a reader that allocates for a declared size before checking it fails
// (or is killed) instead of quietly using gigabytes. The child exits 0 when
// the read is InvalidArgument within a second and prints the status.
void ExpectRefusedCheaply(const std::string& path, const std::string& format,
                          const std::string& message_regex) {
  // Re-execute the binary for the child rather than fork() a process that
  // may hold PCL/OpenMP threads.
  GTEST_FLAG_SET(death_test_style, "threadsafe");
  EXPECT_EXIT(
      {
        ::vantage::testing::ExitRefusedQuickly(
            [&] { return ReadPointCloudFile(path, format).status(); });
      },
      ::testing::ExitedWithCode(0), message_regex);
}

constexpr char kXyzPlyHeader[] =
    "ply\nformat binary_little_endian 1.0\nelement vertex 200000000\n"
    "property float x\nproperty float y\nproperty float z\nend_header\n";
constexpr char kXyzPcdHeader[] =
    "VERSION 0.7\nFIELDS x y z\nSIZE 4 4 4\nTYPE F F F\nCOUNT 1 1 1\n"
    "WIDTH 200000000\nHEIGHT 1\nPOINTS 200000000\nDATA binary\n";

TEST(ReadPointCloudFile, ReadsAsciiPlyAndPcd) {
  TempDir dir;
  std::ofstream(dir.File("a.ply"))
      << "ply\nformat ascii 1.0\nelement vertex 3\nproperty float x\nproperty "
         "float y\n"
         "property float z\nend_header\n1 2 3\n4 5 6\n7 8 9\n";
  std::ofstream(dir.File("a.pcd"))
      << "# .PCD v0.7\nVERSION 0.7\nFIELDS x y z\nSIZE 4 4 4\nTYPE F F "
         "F\nCOUNT 1 1 1\n"
         "WIDTH 2\nHEIGHT 1\nVIEWPOINT 0 0 0 1 0 0 0\nPOINTS 2\nDATA "
         "ascii\n1 1 1\n2 2 2\n";
  auto ply = ReadPointCloudFile(dir.File("a.ply"), "ply");
  ASSERT_OK(ply);
  EXPECT_EQ(ply->size(), 3u);
  EXPECT_EQ(ply->points[2], Eigen::Vector3d(7, 8, 9));
  auto pcd = ReadPointCloudFile(dir.File("a.pcd"), "pcd");
  ASSERT_OK(pcd);
  EXPECT_EQ(pcd->size(), 2u);
}

TEST(ReadPointCloudFile, ReadsBinaryPlyAndPcdWithExactlyTheDeclaredSize) {
  // The size checks below must not refuse honest binary files, including a
  // PLY with a face list after the vertices.
  TempDir dir;
  std::string ply =
      "ply\nformat binary_little_endian 1.0\nelement vertex 3\n"
      "property float x\nproperty float y\nproperty float z\n"
      "element face 1\nproperty list uchar int vertex_indices\nend_header\n";
  const float v[9] = {1, 2, 3, 4, 5, 6, 7, 8, 9};
  ply.append(reinterpret_cast<const char*>(v), sizeof(v));
  const int face[3] = {0, 1, 2};
  ply.push_back(3);
  ply.append(reinterpret_cast<const char*>(face), sizeof(face));
  auto p = ReadPointCloudFile(Write(dir, "b.ply", ply), "ply");
  ASSERT_OK(p);
  EXPECT_EQ(p->size(), 3u);
  std::string pcd =
      "VERSION 0.7\nFIELDS x y z\nSIZE 4 4 4\nTYPE F F F\nCOUNT 1 1 1\n"
      "WIDTH 3\nHEIGHT 1\nPOINTS 3\nDATA binary\n";
  pcd.append(reinterpret_cast<const char*>(v), sizeof(v));
  auto q = ReadPointCloudFile(Write(dir, "b.pcd", pcd), "pcd");
  ASSERT_OK(q);
  EXPECT_EQ(q->size(), 3u);
  EXPECT_EQ(q->points[1], Eigen::Vector3d(4, 5, 6));
}

TEST(ReadPointCloudFile, RejectsMalformedFiles) {
  TempDir dir;
  std::ofstream(dir.File("bad.ply"))
      << "ply\nformat ascii 1.0\nelement vertex 3\nend_heade\n";
  EXPECT_FALSE(ReadPointCloudFile(dir.File("bad.ply"), "ply").ok());
  std::ofstream(dir.File("bad.pcd")) << "garbage\n";
  EXPECT_FALSE(ReadPointCloudFile(dir.File("bad.pcd"), "pcd").ok());
  EXPECT_FALSE(ReadPointCloudFile(dir.File("missing.ply"), "ply").ok());
  std::ofstream(dir.File("noxyz.pcd"))
      << "VERSION 0.7\nFIELDS a b\nPOINTS 1\nDATA ascii\n1 2\n";
  EXPECT_THAT(
      ReadPointCloudFile(dir.File("noxyz.pcd"), "pcd"),
      StatusIs(absl::StatusCode::kInvalidArgument, HasSubstr("x, y and z")));
  EXPECT_FALSE(ReadPointCloudFile(dir.File("bad.ply"), "xyz").ok());
}

TEST(ReadPointCloudFile, RejectsBodiesShorterThanTheHeaderDeclares) {
  TempDir dir;
  std::ofstream(dir.File("short.pcd"))
      << "VERSION 0.7\nFIELDS x y z\nSIZE 4 4 4\nTYPE F F F\nCOUNT 1 1 1\n"
         "WIDTH 5\nHEIGHT 1\nPOINTS 5\nDATA binary\n1 1 1\n";
  EXPECT_THAT(ReadPointCloudFile(dir.File("short.pcd"), "pcd"),
              StatusIs(absl::StatusCode::kInvalidArgument,
                       HasSubstr("declares 5 points")));
  std::ofstream(dir.File("short.ply"))
      << "ply\nformat binary_little_endian 1.0\nelement vertex 1000\n"
         "property float x\nproperty float y\nproperty float z\nend_header\nxx";
  EXPECT_THAT(
      ReadPointCloudFile(dir.File("short.ply"), "ply"),
      StatusIs(absl::StatusCode::kInvalidArgument, HasSubstr("declares 1000")));
}

TEST(ReadPointCloudFile, RefusesA243BytePlyDeclaring200MillionPoints) {
  TempDir dir;
  std::string ply = kXyzPlyHeader;
  ply.resize(243, '\0');
  const std::string path = Write(dir, "huge.ply", ply);
  EXPECT_THAT(ReadPointCloudFile(path, "ply"),
              StatusIs(absl::StatusCode::kInvalidArgument,
                       HasSubstr("declares 200000000")));
  ExpectRefusedCheaply(path, "ply", "declares 200000000");
  // The same count in ASCII: every value needs at least two bytes.
  std::string ascii = kXyzPlyHeader;
  ascii.replace(ascii.find("binary_little_endian"), 20, "ascii");
  ascii += "1 2 3\n";
  const std::string apath = Write(dir, "huge_ascii.ply", ascii);
  ExpectRefusedCheaply(apath, "ply", "declares 200000000");
}

TEST(ReadPointCloudFile, RefusesA130BytePcdDeclaring200MillionPoints) {
  TempDir dir;
  std::string pcd = kXyzPcdHeader;
  pcd.resize(130, '\0');
  const std::string path = Write(dir, "huge.pcd", pcd);
  EXPECT_THAT(ReadPointCloudFile(path, "pcd"),
              StatusIs(absl::StatusCode::kInvalidArgument,
                       HasSubstr("declares 200000000 points")));
  ExpectRefusedCheaply(path, "pcd", "declares 200000000 points");
  std::string ascii = kXyzPcdHeader;
  ascii.replace(ascii.find("DATA binary"), 11, "DATA ascii");
  ascii += "1 2 3\n";
  ExpectRefusedCheaply(Write(dir, "huge_ascii.pcd", ascii), "pcd",
                       "declares 200000000 points");
  std::string lzf = kXyzPcdHeader;
  lzf.replace(lzf.find("DATA binary"), 11, "DATA binary_compressed");
  lzf.resize(lzf.size() + 16, '\0');
  ExpectRefusedCheaply(Write(dir, "huge_lzf.pcd", lzf), "pcd",
                       "declares 200000000 points");
}

TEST(ReadPointCloudFile, RejectsInconsistentPcdHeaders) {
  TempDir dir;
  const std::string body(36, '\0');
  struct Case {
    const char* header;
    const char* message;
  };
  for (const Case& c : {
           // WIDTH x HEIGHT wraps a 32-bit product to POINTS.
           Case{"VERSION 0.7\nFIELDS x y z\nSIZE 4 4 4\nTYPE F F F\nCOUNT 1 1 "
                "1\nWIDTH 65536\nHEIGHT 65537\nPOINTS 65536\nDATA binary\n",
                "WIDTH 65536 x HEIGHT 65537"},
           Case{"VERSION 0.7\nFIELDS x y z\nSIZE 4 4\nTYPE F F F\nCOUNT 1 1 "
                "1\nWIDTH 3\nHEIGHT 1\nPOINTS 3\nDATA binary\n",
                "SIZE"},
           Case{"VERSION 0.7\nFIELDS x y z\nSIZE 4 4 3\nTYPE F F F\nCOUNT 1 1 "
                "1\nWIDTH 3\nHEIGHT 1\nPOINTS 3\nDATA binary\n",
                "SIZE"},
           Case{"VERSION 0.7\nFIELDS x y z\nSIZE 4 4 4\nTYPE F F Q\nCOUNT 1 1 "
                "1\nWIDTH 3\nHEIGHT 1\nPOINTS 3\nDATA binary\n",
                "TYPE"},
           Case{"VERSION 0.7\nFIELDS x y z\nSIZE 4 4 4\nTYPE F F F\nCOUNT 1 1 "
                "4294967295\nWIDTH 3\nHEIGHT 1\nPOINTS 3\nDATA binary\n",
                "COUNT"},
           Case{"VERSION 0.7\nFIELDS x y z\nSIZE 4 4 4\nTYPE F F F\nCOUNT 1 1 "
                "1\nWIDTH 3\nHEIGHT 1\nPOINTS -3\nDATA binary\n",
                "POINTS"},
       }) {
    EXPECT_THAT(
        ReadPointCloudFile(Write(dir, "h.pcd", c.header + body), "pcd"),
        StatusIs(absl::StatusCode::kInvalidArgument, HasSubstr(c.message)))
        << c.header;
  }
}

// Found by fuzz_pcd (docs/fuzzing.md): PCL stops reading the header at a
// line it does not know ("COUN" here), then fills a cloud of WIDTH x HEIGHT
// points from none, writing out of bounds. Such a header is refused before
// PCL sees the file.
TEST(ReadPointCloudFile, RefusesPcdHeadersWithUnknownEntries) {
  TempDir dir;
  const std::string body(24, '\0');
  for (const std::string header :
       {"VERSION 0.7\nFIELDS x y z\nSIZE 4 4 4\nTYPE F F F\nCOUN T2 1 "
        "1\nWIDTH 2\nHEIGHT 1\nVIEWPNO  0TI0 0 1 0 0 0\nPOINTS 2\nDATA "
        "binary\n",
        "VERSION 0.7\nFIELDS x y z\nSIZE 4 4 4\nTYPE F F F\nWIDTH 2\nHEIGHT "
        "1\nPOINTS 2\nXYZ 1\nDATA binary\n"}) {
    EXPECT_THAT(ReadPointCloudFile(Write(dir, "u.pcd", header + body), "pcd"),
                StatusIs(absl::StatusCode::kInvalidArgument,
                         HasSubstr("unknown entry")))
        << header;
  }
}

TEST(ReadPointCloudFile, RejectsInconsistentPlyHeaders) {
  TempDir dir;
  const std::string body(36, '\0');
  struct Case {
    const char* header;
    const char* message;
  };
  for (const Case& c : {
           Case{"ply\nformat binary_little_endian 1.0\nelement vertex -3\n"
                "property float x\nproperty float y\nproperty float "
                "z\nend_header\n",
                "element vertex"},
           Case{"ply\nformat binary_little_endian 1.0\nelement vertex 3\n"
                "property quad x\nproperty float y\nproperty float "
                "z\nend_header\n",
                "property type 'quad'"},
           Case{"ply\nformat binary_sideways 1.0\nelement vertex 3\n"
                "property float x\nproperty float y\nproperty float "
                "z\nend_header\n",
                "format"},
           // A face list counted in the billions after the vertices.
           Case{"ply\nformat binary_little_endian 1.0\nelement vertex 3\n"
                "property float x\nproperty float y\nproperty float z\n"
                "element face 4000000000\nproperty list uchar int "
                "vertex_indices\nend_header\n",
                "declares 4000000000 face"},
       }) {
    EXPECT_THAT(
        ReadPointCloudFile(Write(dir, "h.ply", c.header + body), "ply"),
        StatusIs(absl::StatusCode::kInvalidArgument, HasSubstr(c.message)))
        << c.header;
  }
}

TEST(ReadPointCloudFile, RefusesInfiniteCoordinatesNamingThePoint) {
  TempDir dir;
  const float inf = std::numeric_limits<float>::infinity();
  std::string ply =
      "ply\nformat binary_little_endian 1.0\nelement vertex 3\n"
      "property float x\nproperty float y\nproperty float z\nend_header\n";
  const float p[9] = {1, 2, 3, 4, inf, 6, 7, 8, 9};
  ply.append(reinterpret_cast<const char*>(p), sizeof(p));
  EXPECT_THAT(ReadPointCloudFile(Write(dir, "inf.ply", ply), "ply"),
              StatusIs(absl::StatusCode::kInvalidArgument,
                       HasSubstr("point 1: non-finite coordinate")));
  std::string pcd =
      "VERSION 0.7\nFIELDS x y z\nSIZE 4 4 4\nTYPE F F F\nCOUNT 1 1 1\n"
      "WIDTH 2\nHEIGHT 1\nPOINTS 2\nDATA binary\n";
  const float v[6] = {1, 2, 3, 4, 5, -inf};
  pcd.append(reinterpret_cast<const char*>(v), sizeof(v));
  EXPECT_THAT(ReadPointCloudFile(Write(dir, "inf.pcd", pcd), "pcd"),
              StatusIs(absl::StatusCode::kInvalidArgument,
                       HasSubstr("point 1: non-finite coordinate")));
}

TEST(ReadPointCloudFile, SkipsNanPointsOfOrganisedClouds) {
  // PCL marks "no return" pixels of an organised (depth camera) cloud with
  // NaN; those are absent points, not hostile ones.
  TempDir dir;
  std::string pcd =
      "VERSION 0.7\nFIELDS x y z\nSIZE 4 4 4\nTYPE F F F\nCOUNT 1 1 1\n"
      "WIDTH 2\nHEIGHT 1\nPOINTS 2\nDATA binary\n";
  const float nan = std::numeric_limits<float>::quiet_NaN();
  const float v[6] = {1, 2, 3, nan, nan, nan};
  pcd.append(reinterpret_cast<const char*>(v), sizeof(v));
  auto c = ReadPointCloudFile(Write(dir, "nan.pcd", pcd), "pcd");
  ASSERT_OK(c);
  EXPECT_EQ(c->size(), 1u);
}

TEST(ReadPointCloudFile, NeverReadsCoordinatesAsSilentZeros) {
  // Double-precision coordinates: read correctly or refused, never lost.
  TempDir dir;
  std::string ply =
      "ply\nformat binary_little_endian 1.0\nelement vertex 2\n"
      "property double x\nproperty double y\nproperty double z\nend_header\n";
  const double v[6] = {1, 2, 3, 4, 5, 6};
  ply.append(reinterpret_cast<const char*>(v), sizeof(v));
  auto p = ReadPointCloudFile(Write(dir, "d.ply", ply), "ply");
  if (p.ok()) {
    ASSERT_EQ(p->size(), 2u);
    EXPECT_EQ(p->points[1], Eigen::Vector3d(4, 5, 6));
  } else {
    EXPECT_THAT(
        p, StatusIs(absl::StatusCode::kInvalidArgument, HasSubstr("float")));
  }
  std::string pcd =
      "VERSION 0.7\nFIELDS x y z\nSIZE 8 8 8\nTYPE F F F\nCOUNT 1 1 1\n"
      "WIDTH 2\nHEIGHT 1\nPOINTS 2\nDATA binary\n";
  pcd.append(reinterpret_cast<const char*>(v), sizeof(v));
  auto q = ReadPointCloudFile(Write(dir, "d.pcd", pcd), "pcd");
  if (q.ok()) {
    ASSERT_EQ(q->size(), 2u);
    EXPECT_EQ(q->points[1], Eigen::Vector3d(4, 5, 6));
  } else {
    EXPECT_THAT(
        q, StatusIs(absl::StatusCode::kInvalidArgument, HasSubstr("float")));
  }
}

// --- PLY meshes ---------------------------------------------------------

constexpr char kAsciiQuadPly[] =
    "ply\nformat ascii 1.0\ncomment a unit square and a triangle\n"
    "element vertex 5\nproperty float x\nproperty float y\nproperty float z\n"
    "property uchar red\nelement face 2\n"
    "property list uchar int vertex_indices\nproperty uchar flags\n"
    "element edge 1\nproperty int vertex1\nproperty int vertex2\n"
    "end_header\n"
    "0 0 0 9\n1 0 0 9\n1 1 0 9\n0 1 0 9\n0.5 0.5 2 9\n"
    "4 0 1 2 3 7\n3 0 1 4 7\n0 1\n";

std::string Be32(uint32_t v) {
  std::string s(4, '\0');
  for (int k = 0; k < 4; ++k)
    s[static_cast<size_t>(k)] = static_cast<char>(v >> (8 * (3 - k)));
  return s;
}
std::string BeDouble(double d) {
  uint64_t b;
  std::memcpy(&b, &d, 8);
  std::string s(8, '\0');
  for (int k = 0; k < 8; ++k)
    s[static_cast<size_t>(k)] = static_cast<char>(b >> (8 * (7 - k)));
  return s;
}

TEST(ReadMeshFile, ReadsAsciiPolygonsFanTriangulatedSkippingOtherData) {
  TempDir dir;
  auto m = ReadMeshFile(Write(dir, "q.ply", kAsciiQuadPly));
  ASSERT_OK(m);
  ASSERT_EQ(m->vertices.size(), 5u);
  EXPECT_EQ(m->vertices[4], Eigen::Vector3d(0.5, 0.5, 2));
  ASSERT_EQ(m->triangles.size(), 3u);
  EXPECT_EQ(m->triangles[1], Eigen::Vector3i(0, 2, 3));
  EXPECT_EQ(m->triangles[2], Eigen::Vector3i(0, 1, 4));
}

TEST(ReadMeshFile, ReadsBigEndianDoublesAndUintLists) {
  TempDir dir;
  std::string ply =
      "ply\nformat binary_big_endian 1.0\nelement vertex 3\n"
      "property double x\nproperty double y\nproperty double z\n"
      "element face 1\nproperty list uint uint vertex_index\nend_header\n";
  // Projected coordinates that float32 could not hold to the millimetre.
  for (const double v : {85123.456, 447001.002, 1.5, 85124.0, 447001.0, 1.5,
                         85123.0, 447002.0, 1.5})
    ply += BeDouble(v);
  ply += Be32(3) + Be32(0) + Be32(1) + Be32(2);
  auto m = ReadMeshFile(Write(dir, "be.ply", ply));
  ASSERT_OK(m);
  EXPECT_EQ(m->vertices[0], Eigen::Vector3d(85123.456, 447001.002, 1.5));
  ASSERT_EQ(m->triangles.size(), 1u);
  EXPECT_EQ(m->triangles[0], Eigen::Vector3i(0, 1, 2));
}

TEST(ReadMeshFile, RejectsMalformedMeshes) {
  TempDir dir;
  const auto bad = [&](const std::string& body, const std::string& what) {
    EXPECT_THAT(ReadMeshFile(Write(dir, "bad.ply", body)),
                StatusIs(absl::StatusCode::kInvalidArgument, HasSubstr(what)))
        << body;
  };
  const std::string head =
      "ply\nformat ascii 1.0\nelement vertex 3\nproperty float x\n"
      "property float y\nproperty float z\nelement face 1\n"
      "property list uchar int vertex_indices\nend_header\n";
  bad("PLY\n", "not a PLY file");
  bad("ply\nformat ascii 1.0\nelement vertex 3\n", "end_header");
  bad("ply\nformat ascii 1.0\nelement vertex 3\nproperty float x\n"
      "property float y\nproperty float z\nend_header\n0 0 0\n1 0 0\n0 1 0\n",
      "no face element");
  bad("ply\nformat ascii 1.0\nelement vertex 1\nproperty float x\n"
      "element face 1\nproperty list uchar int vertex_indices\n"
      "end_header\n0\n3 0 0 0\n",
      "x, y and z");
  bad(head + "0 0 0\n1 0 0\n0 1 0\n3 0 1 3\n", "index 3 out of range");
  bad(head + "0 0 0\n1 0 0\n0 1 0\n3 0 -1 2\n", "out of range");
  bad(head + "0 0 0\n1 0 0\n0 1 0\n3 0 1.5 2\n", "out of range");
  bad(head + "0 0 0\n1 0 0\n0 1 0\n2 0 1\n", "needs 3");
  bad(head + "0 0 0\n1 0 nan\n0 1 0\n3 0 1 2\n", "non-finite");
  bad(head + "0 0 0\n1 0 inf\n0 1 0\n3 0 1 2\n", "non-finite");
  bad(head + "0 0 0\n1 0 zero\n0 1 0\n3 0 1 2\n", "non-number");
  bad(head + "0 0 0\n1 0 0\n0 1 0\n", "need at least");
  bad(head + "0 0 0\n1 0 0\n0 1 0\n200 0 1 2 0 1 2 0 1 2\n",
      "more than the data holds");
  bad("ply\nformat ascii 1.0\nelement vertex 3\nproperty float x\n"
      "property float y\nproperty float z\nelement face 0\n"
      "property list uchar int vertex_indices\nend_header\n0 0 0\n1 0 0\n"
      "0 1 0\n",
      "no faces");
  bad("ply\nformat ascii 1.0\nelement vertex 3\nproperty float x\n"
      "property float y\nproperty float z\nelement face 1\n"
      "property list float int vertex_indices\nend_header\n",
      "bad list types");
  // A binary face whose uint list count claims 4 billion indices.
  std::string huge =
      "ply\nformat binary_little_endian 1.0\nelement vertex 3\n"
      "property float x\nproperty float y\nproperty float z\n"
      "element face 1\nproperty list uint int vertex_indices\nend_header\n";
  huge += std::string(36, '\0');
  huge += std::string("\xff\xff\xff\xff", 4) + std::string(12, '\0');
  bad(huge, "more than the data holds");
  EXPECT_THAT(ReadMeshFile(dir.File("none.ply")),
              StatusIs(absl::StatusCode::kNotFound, HasSubstr("cannot open")));
}

TEST(ReadMeshFile, RejectsEveryTruncationAndSurvivesBitFlips) {
  TempDir dir;
  const std::string full = kAsciiQuadPly;
  // The edge element is last: cutting into it, or anything before it,
  // must fail (a cut that only drops the final newline still parses).
  for (size_t n = 0; n + 1 < full.size(); ++n) {
    EXPECT_FALSE(ReadMeshFile(Write(dir, "t.ply", full.substr(0, n))).ok())
        << n;
  }
  std::mt19937 rng(11);
  for (int trial = 0; trial < 300; ++trial) {
    std::string s = full;
    for (int k = 0; k < 2; ++k) {
      const size_t at = rng() % s.size();
      s[at] = static_cast<char>(s[at] ^ (1 << (rng() % 8)));
    }
    const auto m = ReadMeshFile(Write(dir, "f.ply", s));
    if (!m.ok()) continue;
    for (const auto& t : m->triangles)
      for (int k = 0; k < 3; ++k)
        ASSERT_LT(static_cast<size_t>(t[k]), m->vertices.size());
  }
}

// Small files declaring huge meshes are refused before any reservation,
// in a child with a capped address space.
TEST(ReadMeshFile, SmallHostileHeadersNeitherHangNorAllocate) {
  TempDir dir;
  const std::string p =
      Write(dir, "h.ply",
            "ply\nformat binary_little_endian 1.0\nelement vertex 200000000\n"
            "property float x\nproperty float y\nproperty float z\n"
            "element face 1000000000\nproperty list uchar int vertex_indices\n"
            "end_header\n" +
                std::string(64, '\0'));
  GTEST_FLAG_SET(death_test_style, "threadsafe");
  EXPECT_EXIT(
      {
        ::vantage::testing::ExitRefusedQuickly(
            [&] { return ReadMeshFile(p).status(); });
      },
      ::testing::ExitedWithCode(0), "need at least");
}

}  // namespace
}  // namespace vantage::pcl_adapter
