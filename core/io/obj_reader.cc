#include "core/io/obj_reader.h"

#include <algorithm>
#include <fstream>
#include <limits>
#include <map>

#include "core/common/status_macros.h"
#include "core/common/strings.h"
#include "core/io/line_reader.h"

namespace vantage::io {

namespace {}  // namespace

absl::StatusOr<ObjMesh> ReadObj(std::istream& in, const ObjOptions& options) {
  // Indices are stored as int, so no cap may exceed INT_MAX.
  constexpr size_t kIntMax =
      static_cast<size_t>(std::numeric_limits<int>::max());
  const size_t max_vertices = std::min(options.max_vertices, kIntMax);
  const size_t max_triangles = std::min(options.max_triangles, kIntMax);
  LineReader reader(in, 1 << 16);
  ObjMesh out;
  std::map<std::string, int> group_ids;
  int group = -1;
  std::string_view line;
  std::vector<int> face;
  while (true) {
    ASSIGN_OR_RETURN(const bool more, reader.Next(&line));
    if (!more) break;
    const auto f = SplitWhitespace(line);
    if (f.empty() || f[0].starts_with("#")) continue;
    const auto where = [&] { return StrCat("line ", reader.line_number()); };
    if (f[0] == "v") {
      if (f.size() < 4)
        return absl::InvalidArgumentError(
            StrCat(where(), ": vertex needs x y z"));
      if (out.mesh.vertices.size() >= max_vertices) {
        return absl::ResourceExhaustedError(
            StrCat(where(), ": more than ", max_vertices, " vertices"));
      }
      Eigen::Vector3d p;
      for (int k = 0; k < 3; ++k) {
        const auto v = ParseFiniteDouble(f[static_cast<size_t>(k) + 1]);
        if (!v) {
          return absl::InvalidArgumentError(
              StrCat(where(), ": '", f[static_cast<size_t>(k) + 1],
                     "' is not a finite number"));
        }
        p[k] = *v;
      }
      out.mesh.vertices.push_back(p);
    } else if (f[0] == "f") {
      face.clear();
      for (size_t k = 1; k < f.size(); ++k) {
        const std::string_view idx = f[k].substr(0, f[k].find('/'));
        const auto v = ParseInt(idx);
        const int64_t n = static_cast<int64_t>(out.mesh.vertices.size());
        if (!v || *v == 0)
          return absl::InvalidArgumentError(
              StrCat(where(), ": bad vertex index '", f[k], "'"));
        const int64_t i = *v > 0 ? *v - 1 : n + *v;
        if (i < 0 || i >= n) {
          return absl::InvalidArgumentError(StrCat(where(), ": vertex index ",
                                                   *v, " out of range (", n,
                                                   " vertices so far)"));
        }
        face.push_back(static_cast<int>(i));
      }
      if (face.size() < 3)
        return absl::InvalidArgumentError(
            StrCat(where(), ": face with fewer than 3 vertices"));
      if (out.mesh.triangles.size() + (face.size() - 2) > max_triangles) {
        return absl::ResourceExhaustedError(
            StrCat(where(), ": more than ", max_triangles, " triangles"));
      }
      for (size_t k = 1; k + 1 < face.size(); ++k) {
        out.mesh.triangles.emplace_back(face[0], face[k], face[k + 1]);
        out.group_of_triangle.push_back(group);
      }
    } else if (f[0] == "o" || f[0] == "g" || f[0] == "usemtl") {
      const std::string name = f.size() > 1 ? std::string(f[1]) : std::string();
      auto [it, inserted] =
          group_ids.emplace(name, static_cast<int>(out.groups.size()));
      if (inserted) out.groups.push_back(name);
      group = it->second;
    }
  }
  if (out.mesh.triangles.empty())
    return absl::InvalidArgumentError("OBJ file has no faces");
  return out;
}

absl::StatusOr<ObjMesh> ReadObjFile(const std::string& path,
                                    const ObjOptions& options) {
  std::ifstream in(path, std::ios::binary);
  if (!in) return absl::NotFoundError(StrCat("cannot open ", path));
  return ReadObj(in, options);
}

}  // namespace vantage::io
