#include "core/io/obj_reader.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <limits>
#include <sstream>

#include "tests/support/status_matchers.h"
#include "tests/support/temp_dir.h"

namespace vantage::io {
namespace {

using ::testing::HasSubstr;
using ::vantage::testing::StatusIs;

absl::StatusOr<ObjMesh> Parse(const std::string& s) {
  std::istringstream in(s);
  return ReadObj(in);
}

TEST(ReadObj, ReadsTheDelftMesh) {
  auto m = ReadObjFile(
      ::vantage::testing::SharedData("ahn3-delft/testarea_lod1.obj"));
  ASSERT_OK(m);
  EXPECT_EQ(m->mesh.vertices.size(), 14760u);
  EXPECT_EQ(m->mesh.triangles.size(), 28619u);
  EXPECT_THAT(m->groups, ::testing::Contains("Building"));
  EXPECT_EQ(m->group_of_triangle.size(), m->mesh.triangles.size());
}

TEST(ReadObj, FanTriangulatesAndResolvesNegativeAndSlashIndices) {
  auto m =
      Parse("v 0 0 0\nv 1 0 0\nv 1 1 0\nv 0 1 0\ng roof\nf 1/1/1 2//2 -2 -1\n");
  ASSERT_OK(m);
  ASSERT_EQ(m->mesh.triangles.size(), 2u);
  EXPECT_EQ(m->mesh.triangles[1], Eigen::Vector3i(0, 2, 3));
  EXPECT_EQ(m->group_of_triangle[0], 0);
}

TEST(ReadObj, RejectsMalformedInput) {
  EXPECT_THAT(Parse("v 0 0\n"), StatusIs(absl::StatusCode::kInvalidArgument,
                                         HasSubstr("line 1")));
  EXPECT_THAT(Parse("v 0 0 nan\n"), StatusIs(absl::StatusCode::kInvalidArgument,
                                             HasSubstr("finite")));
  EXPECT_THAT(Parse("v 0 0 0\nv 1 0 0\nv 1 1 0\nf 1 2 9\n"),
              StatusIs(absl::StatusCode::kInvalidArgument,
                       HasSubstr("line 4: vertex index 9 out of range")));
  EXPECT_THAT(
      Parse("v 0 0 0\nv 1 0 0\nf 1 2\n"),
      StatusIs(absl::StatusCode::kInvalidArgument, HasSubstr("fewer than 3")));
  EXPECT_THAT(Parse("# nothing\n"), StatusIs(absl::StatusCode::kInvalidArgument,
                                             HasSubstr("no faces")));
  EXPECT_THAT(Parse("v 0 0 0\nf a b c\n"),
              StatusIs(absl::StatusCode::kInvalidArgument,
                       HasSubstr("bad vertex index")));
}

TEST(ReadObj, RejectsNonFiniteAndOverflowingNumbers) {
  EXPECT_THAT(Parse("v 0 0 0\nv 1 0 0\nv 1e999 0 0\n"),
              StatusIs(absl::StatusCode::kInvalidArgument,
                       HasSubstr("line 3: '1e999' is not a finite number")));
  EXPECT_THAT(Parse("v 0 0 0\nv 1 0 0\nv 1 1 0\nf 1 2 99999999999999999999\n"),
              StatusIs(absl::StatusCode::kInvalidArgument,
                       HasSubstr("line 4: bad vertex index")));
  EXPECT_THAT(Parse("v 0 0 0\nv 1 0 0\nv 1 1 0\nf 1 2 -9223372036854775808\n"),
              StatusIs(absl::StatusCode::kInvalidArgument,
                       HasSubstr("line 4: vertex index -9223372036854775808 "
                                 "out of range")));
}

TEST(ReadObj, BoundsVertexAndTriangleCounts) {
  // A 64 KiB line "f 1 1 1 ..." fans into ~32k triangles: 16 bytes of mesh
  // per 2 bytes of file. The caps turn that into an error, not a slow OOM.
  ObjOptions o;
  o.max_vertices = 3;
  std::istringstream four("v 0 0 0\nv 1 0 0\nv 1 1 0\nv 0 1 0\n");
  EXPECT_THAT(ReadObj(four, o),
              StatusIs(absl::StatusCode::kResourceExhausted,
                       HasSubstr("line 4: more than 3 vertices")));
  o = ObjOptions();
  o.max_triangles = 10;
  std::string fan = "v 0 0 0\nv 1 0 0\nv 1 1 0\nf";
  for (int i = 0; i < 100; ++i) fan += " 1 2 3";
  std::istringstream fan_in(fan + "\n");
  EXPECT_THAT(ReadObj(fan_in, o),
              StatusIs(absl::StatusCode::kResourceExhausted,
                       HasSubstr("line 4: more than 10 triangles")));
  // The defaults fit the int indices of TriangleMesh.
  EXPECT_LE(ObjOptions().max_vertices,
            static_cast<size_t>(std::numeric_limits<int>::max()));
}

}  // namespace
}  // namespace vantage::io
