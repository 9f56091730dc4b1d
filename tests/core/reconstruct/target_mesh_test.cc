#include "core/reconstruct/target_mesh.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <cstring>
#include <fstream>
#include <limits>

#include "core/io/cityjson_reader.h"
#include "tests/support/status_matchers.h"
#include "tests/support/temp_dir.h"
#include "tests/support/test_buildings.h"

namespace vantage::reconstruct {
namespace {

using ::testing::HasSubstr;
using ::vantage::testing::SharedData;
using ::vantage::testing::StatusIs;
using ::vantage::testing::TempDir;

// Six times the enclosed volume (positive when wound outward), about the
// first vertex (projected coordinates of 10^6 m would cancel).
double SignedVolume6(const geometry::TriangleMesh& m) {
  const Eigen::Vector3d o = m.vertices[0];
  double v = 0;
  for (const auto& t : m.triangles) {
    v += (m.vertices[static_cast<size_t>(t[0])] - o)
             .dot((m.vertices[static_cast<size_t>(t[1])] - o)
                      .cross(m.vertices[static_cast<size_t>(t[2])] - o));
  }
  return v;
}

geometry::TriangleMesh Reversed(geometry::TriangleMesh m) {
  for (auto& t : m.triangles) std::swap(t[1], t[2]);
  return m;
}

// An axis-aligned box, outward, 12 triangles with shared vertices.
geometry::TriangleMesh Box(double sx, double sy, double sz) {
  geometry::TriangleMesh m;
  for (int i = 0; i < 8; ++i)
    m.vertices.emplace_back(i & 1 ? sx : 0, i & 2 ? sy : 0, i & 4 ? sz : 0);
  const int q[6][4] = {{0, 2, 3, 1}, {4, 5, 7, 6}, {0, 1, 5, 4},
                       {2, 6, 7, 3}, {0, 4, 6, 2}, {1, 3, 7, 5}};
  for (const auto& f : q) {
    m.triangles.emplace_back(f[0], f[1], f[2]);
    m.triangles.emplace_back(f[0], f[2], f[3]);
  }
  return m;
}

std::string WriteOff(const TempDir& dir, const std::string& name,
                     const geometry::TriangleMesh& m) {
  const std::string p = dir.File(name);
  std::ofstream out(p);
  out.precision(17);
  out << "OFF\n" << m.vertices.size() << " " << m.triangles.size() << " 0\n";
  for (const auto& v : m.vertices)
    out << v.x() << " " << v.y() << " " << v.z() << "\n";
  for (const auto& t : m.triangles)
    out << "3 " << t[0] << " " << t[1] << " " << t[2] << "\n";
  return p;
}

// A binary little-endian PLY with double coordinates and uchar/int lists.
std::string WritePly(const TempDir& dir, const std::string& name,
                     const geometry::TriangleMesh& m) {
  const std::string p = dir.File(name);
  std::ofstream out(p, std::ios::binary);
  out << "ply\nformat binary_little_endian 1.0\nelement vertex "
      << m.vertices.size()
      << "\nproperty double x\nproperty double y\nproperty double z\n"
         "element face "
      << m.triangles.size()
      << "\nproperty list uchar int vertex_indices\nend_header\n";
  for (const auto& v : m.vertices)
    out.write(reinterpret_cast<const char*>(v.data()), 24);
  for (const auto& t : m.triangles) {
    const unsigned char n = 3;
    out.write(reinterpret_cast<const char*>(&n), 1);
    out.write(reinterpret_cast<const char*>(t.data()), 12);
  }
  return p;
}

struct CityFile {
  const char* path;
  const char* format;
  int buildings;  // Building / BuildingPart objects with geometry
};

// Oracle: the reader's own buildings, counted here with no code of
// LoadTargetMesh: every triangle, the ground ones, and the lowest vertex.
TEST(LoadTargetMesh, ReadsEveryBuildingOfTheRealLod2Models) {
  const CityFile files[] = {
      {"lod2/zurich_subset_lod2.city.json", "cityjson", 161},
      {"lod2/denhaag_subset_lod2.city.json", "cityjson", 9},
      {"lod2/rotterdam_subset_lod2.city.json", "cityjson", 16},
      {"lod2/multi_lod_3dbag.city.json", "cityjson", 10},
      {"lod2/3dbag_delft_small.city.jsonl", "cityjsonseq", 6},
  };
  for (const auto& f : files) {
    SCOPED_TRACE(f.path);
    auto model = io::ReadCityJsonFile(SharedData(f.path));
    ASSERT_OK(model);
    size_t all = 0, ground = 0;
    double low = std::numeric_limits<double>::infinity();
    for (const auto& b : model->buildings) {
      all += b.mesh.triangles.size();
      for (size_t t = 0; t < b.mesh.triangles.size(); ++t)
        ground += b.faces[static_cast<size_t>(b.face_of_triangle[t])].type ==
                  io::SurfaceType::kGround;
      for (const auto& v : b.mesh.vertices) low = std::min(low, v.z());
    }
    ASSERT_GT(ground, 0u);
    TargetMeshOptions with_ground;
    with_ground.include_ground = true;
    auto without =
        LoadTargetMesh(SharedData(f.path), f.format, {}, NeverCancelled());
    auto with = LoadTargetMesh(SharedData(f.path), f.format, with_ground,
                               NeverCancelled());
    ASSERT_OK(without);
    ASSERT_OK(with);
    EXPECT_EQ(with->building_count, f.buildings);
    EXPECT_EQ(static_cast<int>(with->building_ids.size()), f.buildings);
    EXPECT_EQ(with->mesh.triangles.size() + with->degenerate_dropped, all);
    EXPECT_EQ(without->mesh.triangles.size() + without->degenerate_dropped,
              all - ground);
    EXPECT_EQ(with->building_of_triangle.size(), with->mesh.triangles.size());
    EXPECT_DOUBLE_EQ(with->ground_z, low);
    EXPECT_DOUBLE_EQ(without->ground_z, low);
    // The files' solids are wound outward: nothing is flipped, and the
    // whole model encloses a positive volume.
    EXPECT_EQ(with->flipped_shells, 0);
    EXPECT_GT(SignedVolume6(with->mesh), 0);
    for (const int b : with->building_of_triangle) {
      ASSERT_GE(b, 0);
      ASSERT_LT(b, f.buildings);
    }
  }
}

TEST(LoadTargetMesh, ReadsTheDelftObjDroppingItsDegenerateTriangles) {
  auto m = LoadTargetMesh(SharedData("ahn3-delft/testarea_lod1.obj"), "obj", {},
                          NeverCancelled());
  ASSERT_OK(m);
  // 28,619 triangles in the file; 3 of them have no area.
  EXPECT_EQ(m->mesh.triangles.size(), 28616u);
  EXPECT_EQ(m->degenerate_dropped, 3);
  EXPECT_EQ(m->building_count, 1);
  EXPECT_EQ(m->building_of_triangle.size(), m->mesh.triangles.size());
  EXPECT_LT(m->ground_z, 0.0);
  EXPECT_GT(m->ground_z, -2.0);
  for (size_t t = 0; t < m->mesh.triangles.size(); ++t)
    ASSERT_GT(m->mesh.Area(t), 0) << t;
}

TEST(LoadTargetMesh, FlipsInwardClosedShellsAndKeepsOutwardOnes) {
  TempDir dir;
  geometry::TriangleMesh two = Box(10, 6, 4);
  // A second, separate box wound inward.
  const geometry::TriangleMesh in = Reversed(Box(3, 3, 3));
  const int base = static_cast<int>(two.vertices.size());
  for (const auto& v : in.vertices)
    two.vertices.push_back(v + Eigen::Vector3d(20, 0, 0));
  for (const auto& t : in.triangles)
    two.triangles.push_back(t + Eigen::Vector3i::Constant(base));
  auto m = LoadTargetMesh(WriteOff(dir, "two.off", two), "off", {},
                          NeverCancelled());
  ASSERT_OK(m);
  EXPECT_EQ(m->flipped_shells, 1);
  ASSERT_EQ(m->mesh.triangles.size(), 24u);
  EXPECT_NEAR(SignedVolume6(m->mesh), 6 * (10 * 6 * 4 + 27), 1e-6);
  EXPECT_THAT(m->notes, ::testing::Contains(HasSubstr("1 of 2 shells")));
  // The inward box's triangles now face out: its top looks up.
  for (size_t t = 12; t < 24; ++t) {
    const Eigen::Vector3d c =
        (m->mesh.vertices[static_cast<size_t>(m->mesh.triangles[t][0])] +
         m->mesh.vertices[static_cast<size_t>(m->mesh.triangles[t][1])] +
         m->mesh.vertices[static_cast<size_t>(m->mesh.triangles[t][2])]) /
        3;
    EXPECT_GT(m->mesh.Normal(t).dot(c - Eigen::Vector3d(21.5, 1.5, 1.5)), 0);
  }
}

// The generated buildings have T-junctions (walls split finer than the
// roof): not edge-closed, so the ray-parity vote must decide.
TEST(LoadTargetMesh, FlipsAnInwardShellWithTJunctions) {
  TempDir dir;
  const geometry::TriangleMesh l = vantage::testing::CourtyardBuilding(3.0);
  const double v0 = SignedVolume6(l);
  ASSERT_GT(v0, 0);
  auto out =
      LoadTargetMesh(WriteOff(dir, "l.off", l), "off", {}, NeverCancelled());
  auto in = LoadTargetMesh(WriteOff(dir, "r.off", Reversed(l)), "off", {},
                           NeverCancelled());
  ASSERT_OK(out);
  ASSERT_OK(in);
  EXPECT_EQ(out->flipped_shells, 0);
  EXPECT_EQ(in->flipped_shells, 1);
  EXPECT_NEAR(SignedVolume6(in->mesh), v0, 1e-6 * v0);
}

TEST(LoadTargetMesh, KeepsAnOpenSurfaceAsWrittenAndSaysSo) {
  TempDir dir;
  geometry::TriangleMesh quad;
  quad.vertices = {{0, 0, 0}, {0, 1, 0}, {1, 1, 0}, {1, 0, 0}};  // faces down
  quad.triangles = {{0, 1, 2}, {0, 2, 3}};
  auto m =
      LoadTargetMesh(WriteOff(dir, "q.off", quad), "off", {}, NeverCancelled());
  ASSERT_OK(m);
  EXPECT_EQ(m->flipped_shells, 0);
  EXPECT_LT(m->mesh.Normal(0).z(), -0.99);
  EXPECT_THAT(m->notes, ::testing::Contains(HasSubstr("open surfaces")));
}

TEST(LoadTargetMesh, ReadsPlyAndOffWrittenHereAndDropsDegenerates) {
  TempDir dir;
  geometry::TriangleMesh box = Box(4, 5, 6);
  for (auto& v : box.vertices) v += Eigen::Vector3d(85000, 447000, -1);
  box.triangles.emplace_back(0, 0, 1);  // repeated vertex
  box.triangles.emplace_back(0, 1, 1);
  for (const auto& [path, format] :
       {std::pair{WritePly(dir, "b.ply", box), std::string("ply")},
        std::pair{WriteOff(dir, "b.off", box), std::string("off")}}) {
    SCOPED_TRACE(format);
    auto m = LoadTargetMesh(path, format, {}, NeverCancelled());
    ASSERT_OK(m);
    EXPECT_EQ(m->mesh.triangles.size(), 12u);
    EXPECT_EQ(m->mesh.vertices.size(), 8u);
    EXPECT_EQ(m->degenerate_dropped, 2);
    EXPECT_DOUBLE_EQ(m->ground_z, -1);
    EXPECT_NEAR(SignedVolume6(m->mesh) / 6, 4 * 5 * 6, 1e-6);
  }
}

TEST(LoadTargetMesh, RefusesTooManyTrianglesBadFormatsAndEmptyModels) {
  TempDir dir;
  const std::string off = WriteOff(dir, "b.off", Box(1, 1, 1));
  TargetMeshOptions small;
  small.max_triangles = 11;
  EXPECT_THAT(
      LoadTargetMesh(off, "off", small, NeverCancelled()),
      StatusIs(absl::StatusCode::kInvalidArgument, HasSubstr("max_triangles")));
  EXPECT_THAT(
      LoadTargetMesh(WritePly(dir, "b.ply", Box(1, 1, 1)), "ply", small,
                     NeverCancelled()),
      StatusIs(absl::StatusCode::kInvalidArgument, HasSubstr("max_triangles")));
  small.max_triangles = 100;
  EXPECT_THAT(LoadTargetMesh(SharedData("lod2/zurich_subset_lod2.city.json"),
                             "cityjson", small, NeverCancelled()),
              StatusIs(absl::StatusCode::kInvalidArgument,
                       HasSubstr("5142 triangles; at most 100")));
  small.max_triangles = 1000;
  EXPECT_THAT(
      LoadTargetMesh(SharedData("ahn3-delft/testarea_lod1.obj"), "obj", small,
                     NeverCancelled()),
      StatusIs(absl::StatusCode::kInvalidArgument, HasSubstr("max_triangles")));
  EXPECT_THAT(LoadTargetMesh(off, "stl", {}, NeverCancelled()),
              StatusIs(absl::StatusCode::kInvalidArgument,
                       HasSubstr("'stl' is not one of")));
  geometry::TriangleMesh flat;
  flat.vertices = {{0, 0, 0}, {1, 0, 0}, {2, 0, 0}};
  flat.triangles = {{0, 1, 2}};
  EXPECT_THAT(
      LoadTargetMesh(WriteOff(dir, "f.off", flat), "off", {}, NeverCancelled()),
      StatusIs(absl::StatusCode::kInvalidArgument,
               HasSubstr("no usable triangles (1 degenerate")));
  EXPECT_THAT(
      LoadTargetMesh(dir.File("missing.off"), "off", {}, NeverCancelled()),
      StatusIs(absl::StatusCode::kNotFound, HasSubstr("cannot open")));
  CancelToken cancel;
  cancel.Cancel();
  EXPECT_THAT(LoadTargetMesh(off, "off", {}, cancel),
              StatusIs(absl::StatusCode::kCancelled, HasSubstr("cancelled")));
}

}  // namespace
}  // namespace vantage::reconstruct
