#include "core/io/obj_reader.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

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
  auto m = ReadObjFile(::vantage::testing::SharedData("ahn3-delft/testarea_lod1.obj"));
  ASSERT_OK(m);
  EXPECT_EQ(m->mesh.vertices.size(), 14760u);
  EXPECT_EQ(m->mesh.triangles.size(), 28619u);
  EXPECT_THAT(m->groups, ::testing::Contains("Building"));
  EXPECT_EQ(m->group_of_triangle.size(), m->mesh.triangles.size());
}

TEST(ReadObj, FanTriangulatesAndResolvesNegativeAndSlashIndices) {
  auto m = Parse("v 0 0 0\nv 1 0 0\nv 1 1 0\nv 0 1 0\ng roof\nf 1/1/1 2//2 -2 -1\n");
  ASSERT_OK(m);
  ASSERT_EQ(m->mesh.triangles.size(), 2u);
  EXPECT_EQ(m->mesh.triangles[1], Eigen::Vector3i(0, 2, 3));
  EXPECT_EQ(m->group_of_triangle[0], 0);
}

TEST(ReadObj, RejectsMalformedInput) {
  EXPECT_THAT(Parse("v 0 0\n"), StatusIs(absl::StatusCode::kInvalidArgument, HasSubstr("line 1")));
  EXPECT_THAT(Parse("v 0 0 nan\n"), StatusIs(absl::StatusCode::kInvalidArgument, HasSubstr("finite")));
  EXPECT_THAT(Parse("v 0 0 0\nv 1 0 0\nv 1 1 0\nf 1 2 9\n"),
              StatusIs(absl::StatusCode::kInvalidArgument, HasSubstr("line 4: vertex index 9 out of range")));
  EXPECT_THAT(Parse("v 0 0 0\nv 1 0 0\nf 1 2\n"), StatusIs(absl::StatusCode::kInvalidArgument, HasSubstr("fewer than 3")));
  EXPECT_THAT(Parse("# nothing\n"), StatusIs(absl::StatusCode::kInvalidArgument, HasSubstr("no faces")));
  EXPECT_THAT(Parse("v 0 0 0\nf a b c\n"), StatusIs(absl::StatusCode::kInvalidArgument, HasSubstr("bad vertex index")));
}

}  // namespace
}  // namespace vantage::io
