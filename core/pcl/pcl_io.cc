#include "core/pcl/pcl_io.h"

#include <pcl/io/pcd_io.h>
#include <pcl/io/ply_io.h>
#include <pcl/point_types.h>

#include <cmath>
#include <fstream>

#include "core/common/strings.h"

namespace vantage::pcl_adapter {

namespace {

// PCL's readers trust their input (its PCD reader segfaults on a file
// without a FIELDS line), so the header is checked here first: the
// mandatory lines present, with x, y and z among the fields and a positive
// point count.
absl::Status CheckHeader(const std::string& path, const std::string& format) {
  std::ifstream in(path, std::ios::binary);
  if (!in) return absl::NotFoundError(StrCat("cannot open ", path));
  std::string line;
  bool has_x = false, has_y = false, has_z = false, has_count = false, ended = false;
  bool magic = format != "ply";
  for (int n = 0; n < 200 && std::getline(in, line); ++n) {
    if (!line.empty() && line.back() == '\r') line.pop_back();
    const auto words = Split(line, ' ');
    if (format == "ply") {
      if (n == 0) {
        magic = line == "ply";
        if (!magic) break;
        continue;
      }
      if (words.size() >= 3 && words[0] == "element" && words[1] == "vertex") {
        const auto v = ParseInt(words[2]);
        has_count = v && *v > 0;
      }
      if (words.size() >= 3 && words[0] == "property") {
        has_x |= words.back() == "x";
        has_y |= words.back() == "y";
        has_z |= words.back() == "z";
      }
      if (line == "end_header") {
        ended = true;
        break;
      }
    } else {
      if (!words.empty() && words[0] == "FIELDS") {
        for (const auto w : words) {
          has_x |= w == "x";
          has_y |= w == "y";
          has_z |= w == "z";
        }
      }
      if (words.size() >= 2 && words[0] == "POINTS") {
        const auto v = ParseInt(words[1]);
        has_count = v && *v > 0;
      }
      if (!words.empty() && words[0] == "DATA") {
        ended = words.size() >= 2 && (words[1] == "ascii" || words[1] == "binary" || words[1] == "binary_compressed");
        break;
      }
    }
  }
  if (!magic) return absl::InvalidArgumentError("not a PLY file (first line must be 'ply')");
  if (!ended) {
    return absl::InvalidArgumentError(StrCat(ToUpper(format), " header has no ",
                                             format == "ply" ? "end_header" : "valid DATA", " line"));
  }
  if (!(has_x && has_y && has_z)) {
    return absl::InvalidArgumentError(StrCat(ToUpper(format), " header lacks x, y and z fields"));
  }
  if (!has_count) return absl::InvalidArgumentError(StrCat(ToUpper(format), " header declares no points"));
  return absl::OkStatus();
}

}  // namespace

absl::StatusOr<geometry::PointCloud> ReadPointCloudFile(const std::string& path, const std::string& format) {
  if (format != "ply" && format != "pcd") {
    return absl::InvalidArgumentError(StrCat("PCL reads ply or pcd, not '", format, "'"));
  }
  if (absl::Status s = CheckHeader(path, format); !s.ok()) return s;
  pcl::PointCloud<pcl::PointXYZ> pc;
  int rc = -1;
  try {
    if (format == "ply") {
      rc = pcl::io::loadPLYFile(path, pc);
    } else if (format == "pcd") {
      rc = pcl::io::loadPCDFile(path, pc);
    } else {
      return absl::InvalidArgumentError(StrCat("PCL reads ply or pcd, not '", format, "'"));
    }
  } catch (const std::exception& e) {
    return absl::InvalidArgumentError(StrCat("cannot read ", format, " file: ", e.what()));
  }
  if (rc < 0) return absl::InvalidArgumentError(StrCat("not a readable ", ToUpper(format), " point cloud"));
  geometry::PointCloud out;
  out.Reserve(pc.size());
  for (const auto& p : pc) {
    if (std::isfinite(p.x) && std::isfinite(p.y) && std::isfinite(p.z)) out.Add({p.x, p.y, p.z}, 0);
  }
  if (out.size() == 0) return absl::InvalidArgumentError(StrCat("the ", ToUpper(format), " file holds no finite point"));
  return out;
}

}  // namespace vantage::pcl_adapter
