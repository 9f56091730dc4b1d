#pragma once

#include <Eigen/Core>
#include <istream>
#include <map>
#include <string>
#include <vector>

#include "absl/status/statusor.h"
#include "core/geometry/aabb.h"
#include "core/geometry/mesh.h"
#include "core/geometry/triangulate.h"

namespace vantage::io {

enum class SurfaceType { kRoof, kWall, kGround, kOther };

// One polygon of a building's boundary with its semantic type.
struct CityFace {
  SurfaceType type = SurfaceType::kOther;
  // True when the type came from the file's semantics; false when vantage
  // inferred it from the face's orientation (LoD1 models carry none).
  bool semantic = false;
  geometry::Polygon3 polygon;  // scene CRS, metres
};

// A Building or BuildingPart with geometry, at one LoD.
struct CityBuilding {
  std::string id;
  std::string parent_id;  // for a BuildingPart; empty otherwise
  std::string type;       // "Building" / "BuildingPart"
  std::string lod;        // e.g. "2.2", "1"
  std::string
      geometry_type;  // Solid / MultiSurface / CompositeSurface / MultiSolid
  std::vector<CityFace> faces;
  // Triangulation of all faces; face_of_triangle[i] indexes `faces`.
  geometry::TriangleMesh mesh;
  std::vector<int> face_of_triangle;
  geometry::Aabb bbox;
};

struct CityModel {
  std::string version;  // CityJSON version
  // "EPSG:<code>" from metadata.referenceSystem; empty if the file states
  // none.
  std::string crs;
  std::vector<CityBuilding> buildings;
  std::map<std::string, int> object_counts;  // CityObject type -> count
  int64_t vertex_count = 0;
  geometry::Aabb bbox;  // of the buildings' geometry
};

struct CityJsonOptions {
  // Which LoD to take when an object has several: "highest" or a value such
  // as "2.2" / "1.2" (then objects without it fall back to their highest).
  std::string lod = "highest";
  // Documents larger than this are refused with ResourceExhausted before
  // they are parsed. Peak memory is roughly the document size plus 24 bytes
  // per vertex plus ~10x the size of everything that is not "vertices"
  // (nlohmann DOM nodes), so the default keeps a worst case in single-digit
  // GiB.
  size_t max_document_bytes = size_t{512} << 20;
};

// Reads CityJSON 1.0 / 1.1 / 2.0 (one document) or CityJSONSeq (a CityJSON
// header line followed by CityJSONFeature lines). Vertices are decoded with
// `transform` when present. Buildings and BuildingParts are kept with
// Solid / CompositeSolid / MultiSolid / MultiSurface / CompositeSurface
// geometry; their polygons, with holes, are triangulated. Other CityObjects
// are counted only. InvalidArgument with a JSON path for malformed input
// (bad vertex indices, wrong nesting, missing members).
absl::StatusOr<CityModel> ReadCityJson(std::istream& in,
                                       const CityJsonOptions& options = {});
absl::StatusOr<CityModel> ReadCityJsonFile(const std::string& path,
                                           const CityJsonOptions& options = {});

// "https://www.opengis.net/def/crs/EPSG/0/7415", "urn:ogc:def:crs:EPSG::7415"
// or "EPSG:7415" -> "EPSG:7415"; empty if not recognised.
std::string CrsFromReferenceSystem(const std::string& reference_system);

}  // namespace vantage::io
