#include "core/io/cityjson_reader.h"

#include <cmath>
#include <fstream>

#include <nlohmann/json.hpp>

#include "core/common/status_macros.h"
#include "core/common/strings.h"

namespace vantage::io {

namespace {

using Json = nlohmann::json;

constexpr size_t kMaxDocumentBytes = size_t{2} << 30;

struct Transform {
  Eigen::Vector3d scale = Eigen::Vector3d::Ones();
  Eigen::Vector3d translate = Eigen::Vector3d::Zero();
};

absl::StatusOr<Transform> ReadTransform(const Json& doc) {
  Transform t;
  if (!doc.contains("transform")) return t;
  const Json& tr = doc["transform"];
  if (!tr.is_object() || !tr.contains("scale") || !tr.contains("translate") ||
      !tr["scale"].is_array() || tr["scale"].size() != 3 || !tr["translate"].is_array() ||
      tr["translate"].size() != 3) {
    return absl::InvalidArgumentError("transform needs scale[3] and translate[3]");
  }
  for (int i = 0; i < 3; ++i) {
    if (!tr["scale"][i].is_number() || !tr["translate"][i].is_number()) {
      return absl::InvalidArgumentError("transform values must be numbers");
    }
    t.scale[i] = tr["scale"][i].get<double>();
    t.translate[i] = tr["translate"][i].get<double>();
  }
  return t;
}

absl::StatusOr<std::vector<Eigen::Vector3d>> ReadVertices(const Json& doc, const Transform& t,
                                                          const std::string& where) {
  std::vector<Eigen::Vector3d> out;
  if (!doc.contains("vertices") || !doc["vertices"].is_array()) {
    return absl::InvalidArgumentError(StrCat(where, ": no \"vertices\" array"));
  }
  const Json& vs = doc["vertices"];
  out.reserve(vs.size());
  for (size_t i = 0; i < vs.size(); ++i) {
    const Json& v = vs[i];
    if (!v.is_array() || v.size() != 3 || !v[0].is_number() || !v[1].is_number() ||
        !v[2].is_number()) {
      return absl::InvalidArgumentError(StrCat(where, ".vertices[", i, "]: expected [x, y, z]"));
    }
    Eigen::Vector3d p(v[0].get<double>(), v[1].get<double>(), v[2].get<double>());
    p = p.cwiseProduct(t.scale) + t.translate;
    if (!p.allFinite()) return absl::InvalidArgumentError(StrCat(where, ".vertices[", i, "] is not finite"));
    out.push_back(p);
  }
  return out;
}

SurfaceType TypeFromName(const std::string& s) {
  if (s == "RoofSurface") return SurfaceType::kRoof;
  if (s == "WallSurface") return SurfaceType::kWall;
  if (s == "GroundSurface") return SurfaceType::kGround;
  return SurfaceType::kOther;
}

double LodValue(const Json& lod) {
  if (lod.is_number()) return lod.get<double>();
  if (lod.is_string()) {
    const auto v = ParseFiniteDouble(lod.get<std::string>());
    return v ? *v : -1;
  }
  return -1;
}

std::string LodString(const Json& lod) {
  if (lod.is_string()) return lod.get<std::string>();
  if (lod.is_number_integer()) return std::to_string(lod.get<int>());
  if (lod.is_number()) return fmt::format("{}", lod.get<double>());
  return "";
}

struct Builder {
  const std::vector<Eigen::Vector3d>& vertices;
  CityBuilding* b;

  // A surface: [ring, ring, ...], ring = [index, ...].
  absl::Status Surface(const Json& s, const Json* sem_surfaces, const Json* sem_value,
                       const std::string& where) {
    if (!s.is_array() || s.empty()) return absl::InvalidArgumentError(StrCat(where, ": surface must be a non-empty array of rings"));
    CityFace face;
    for (size_t r = 0; r < s.size(); ++r) {
      const Json& ring = s[r];
      if (!ring.is_array()) return absl::InvalidArgumentError(StrCat(where, "[", r, "]: ring must be an array"));
      std::vector<Eigen::Vector3d> pts;
      for (size_t k = 0; k < ring.size(); ++k) {
        if (!ring[k].is_number_integer()) {
          return absl::InvalidArgumentError(StrCat(where, "[", r, "][", k, "]: vertex index must be an integer"));
        }
        const int64_t idx = ring[k].get<int64_t>();
        if (idx < 0 || idx >= static_cast<int64_t>(vertices.size())) {
          return absl::InvalidArgumentError(StrCat(where, "[", r, "][", k, "]: vertex index ", idx,
                                                   " out of range (", vertices.size(), " vertices)"));
        }
        pts.push_back(vertices[static_cast<size_t>(idx)]);
      }
      if (pts.size() >= 3) face.polygon.push_back(std::move(pts));
      else if (r == 0) return absl::OkStatus();  // degenerate outer ring: skip the face
    }
    if (face.polygon.empty()) return absl::OkStatus();
    if (sem_surfaces && sem_value && sem_value->is_number_integer()) {
      const int64_t k = sem_value->get<int64_t>();
      if (k >= 0 && k < static_cast<int64_t>(sem_surfaces->size())) {
        const Json& st = (*sem_surfaces)[static_cast<size_t>(k)];
        if (st.is_object() && st.contains("type") && st["type"].is_string()) {
          face.type = TypeFromName(st["type"].get<std::string>());
          face.semantic = true;
        }
      }
    }
    b->faces.push_back(std::move(face));
    return absl::OkStatus();
  }

  // depth: 1 = MultiSurface (surfaces), 2 = Solid (shells), 3 = MultiSolid.
  absl::Status Walk(const Json& boundaries, const Json* values, int depth, const Json* sem_surfaces,
                    const std::string& where) {
    if (!boundaries.is_array()) return absl::InvalidArgumentError(StrCat(where, ": boundaries must be an array"));
    for (size_t i = 0; i < boundaries.size(); ++i) {
      const Json* v = nullptr;
      if (values && values->is_array() && i < values->size()) v = &(*values)[i];
      const std::string w = StrCat(where, "[", i, "]");
      if (depth == 1) {
        RETURN_IF_ERROR(Surface(boundaries[i], sem_surfaces, v, w));
      } else {
        RETURN_IF_ERROR(Walk(boundaries[i], v, depth - 1, sem_surfaces, w));
      }
    }
    return absl::OkStatus();
  }
};

// Infers roof / wall / ground from orientation for faces without semantics:
// near-vertical -> wall; facing down or lying at the bottom -> ground;
// everything else facing up -> roof.
void InferTypes(CityBuilding* b) {
  double zmin = std::numeric_limits<double>::infinity();
  for (const auto& f : b->faces) {
    for (const auto& p : f.polygon[0]) zmin = std::min(zmin, p.z());
  }
  for (auto& f : b->faces) {
    if (f.semantic) continue;
    const Eigen::Vector3d n = geometry::NewellNormal(f.polygon[0]);
    const double len = n.norm();
    if (len == 0) continue;
    const double nz = n.z() / len;
    double zmax = -std::numeric_limits<double>::infinity();
    for (const auto& p : f.polygon[0]) zmax = std::max(zmax, p.z());
    if (std::abs(nz) < 0.17) {  // within ~10 deg of vertical
      f.type = SurfaceType::kWall;
    } else if (nz < 0 || zmax - zmin < 0.05) {
      f.type = SurfaceType::kGround;
    } else {
      f.type = SurfaceType::kRoof;
    }
  }
}

absl::Status Triangulate(CityBuilding* b, const std::string& where) {
  for (size_t fi = 0; fi < b->faces.size(); ++fi) {
    const auto& poly = b->faces[fi].polygon;
    auto tris = geometry::TriangulatePolygon(poly);
    if (!tris.ok()) return absl::InvalidArgumentError(StrCat(where, " face ", fi, ": ", tris.status().message()));
    const int base = static_cast<int>(b->mesh.vertices.size());
    for (const auto& ring : poly) {
      for (const auto& p : ring) {
        b->mesh.vertices.push_back(p);
        b->bbox.Extend(p);
      }
    }
    for (const auto& t : *tris) {
      b->mesh.triangles.emplace_back(t + Eigen::Vector3i::Constant(base));
      b->face_of_triangle.push_back(static_cast<int>(fi));
    }
  }
  return absl::OkStatus();
}

absl::Status ReadObjects(const Json& objects, const std::vector<Eigen::Vector3d>& vertices,
                         const CityJsonOptions& options, const std::string& where, CityModel* model) {
  if (!objects.is_object()) return absl::InvalidArgumentError(StrCat(where, ": CityObjects must be an object"));
  const double wanted = options.lod == "highest" ? -1 : LodValue(Json(options.lod));
  for (auto it = objects.begin(); it != objects.end(); ++it) {
    const Json& obj = it.value();
    const std::string ow = StrCat(where, ".", it.key());
    if (!obj.is_object() || !obj.contains("type") || !obj["type"].is_string()) {
      return absl::InvalidArgumentError(StrCat(ow, ": CityObject without a type"));
    }
    const std::string type = obj["type"].get<std::string>();
    ++model->object_counts[type];
    if (type != "Building" && type != "BuildingPart") continue;
    if (!obj.contains("geometry") || !obj["geometry"].is_array() || obj["geometry"].empty()) continue;
    // Pick the geometry: the requested LoD, else the highest.
    const Json* chosen = nullptr;
    double chosen_lod = -2;
    for (const Json& g : obj["geometry"]) {
      if (!g.is_object() || !g.contains("type") || !g["type"].is_string()) {
        return absl::InvalidArgumentError(StrCat(ow, ".geometry: entry without a type"));
      }
      const std::string gt = g["type"].get<std::string>();
      if (gt == "GeometryInstance" || gt == "MultiPoint" || gt == "MultiLineString") continue;
      const double lod = g.contains("lod") ? LodValue(g["lod"]) : 0;
      if (wanted >= 0 && std::abs(lod - wanted) < 1e-9) {
        chosen = &g;
        break;
      }
      if (lod > chosen_lod) {
        chosen = &g;
        chosen_lod = lod;
      }
    }
    if (chosen == nullptr) continue;
    const Json& g = *chosen;
    const std::string gt = g["type"].get<std::string>();
    int depth = 0;
    if (gt == "MultiSurface" || gt == "CompositeSurface") depth = 1;
    else if (gt == "Solid") depth = 2;
    else if (gt == "MultiSolid" || gt == "CompositeSolid") depth = 3;
    else return absl::InvalidArgumentError(StrCat(ow, ": unsupported geometry type ", gt));
    if (!g.contains("boundaries")) return absl::InvalidArgumentError(StrCat(ow, ": geometry without boundaries"));
    CityBuilding b;
    b.id = it.key();
    b.type = type;
    b.geometry_type = gt;
    b.lod = g.contains("lod") ? LodString(g["lod"]) : "";
    if (obj.contains("parents") && obj["parents"].is_array() && !obj["parents"].empty() &&
        obj["parents"][0].is_string()) {
      b.parent_id = obj["parents"][0].get<std::string>();
    }
    const Json* sem_surfaces = nullptr;
    const Json* values = nullptr;
    if (g.contains("semantics") && g["semantics"].is_object()) {
      const Json& sem = g["semantics"];
      if (sem.contains("surfaces") && sem["surfaces"].is_array()) sem_surfaces = &sem["surfaces"];
      if (sem.contains("values")) values = &sem["values"];
    }
    Builder builder{vertices, &b};
    RETURN_IF_ERROR(builder.Walk(g["boundaries"], values, depth, sem_surfaces, ow + ".boundaries"));
    if (b.faces.empty()) continue;
    InferTypes(&b);
    RETURN_IF_ERROR(Triangulate(&b, ow));
    model->bbox.Extend(b.bbox.min);
    model->bbox.Extend(b.bbox.max);
    model->buildings.push_back(std::move(b));
  }
  return absl::OkStatus();
}

absl::StatusOr<Json> Parse(const std::string& text, const std::string& what) {
  try {
    return Json::parse(text);
  } catch (const Json::parse_error& e) {
    return absl::InvalidArgumentError(StrCat("invalid JSON in ", what, " at byte offset ", e.byte, ": ", e.what()));
  }
}

absl::Status CheckHeader(const Json& doc, CityModel* model) {
  if (!doc.is_object() || doc.value("type", "") != "CityJSON") {
    return absl::InvalidArgumentError("not a CityJSON document (top-level \"type\" must be \"CityJSON\")");
  }
  model->version = doc.contains("version") && doc["version"].is_string()
                       ? doc["version"].get<std::string>()
                       : "";
  const std::string mm = model->version.substr(0, 3);  // "1.0.3" -> "1.0"
  if (mm != "1.0" && mm != "1.1" && mm != "2.0") {
    return absl::InvalidArgumentError(StrCat("unsupported CityJSON version '", model->version, "' (supported: 1.0, 1.1, 2.0)"));
  }
  if (doc.contains("metadata") && doc["metadata"].is_object()) {
    const Json& md = doc["metadata"];
    // 1.0 used "crs": {"epsg": N}; 1.1+ "referenceSystem".
    if (md.contains("referenceSystem") && md["referenceSystem"].is_string()) {
      model->crs = CrsFromReferenceSystem(md["referenceSystem"].get<std::string>());
    } else if (md.contains("crs") && md["crs"].is_object() && md["crs"].contains("epsg") &&
               md["crs"]["epsg"].is_number_integer()) {
      model->crs = StrCat("EPSG:", md["crs"]["epsg"].get<int>());
    }
  }
  return absl::OkStatus();
}

}  // namespace

std::string CrsFromReferenceSystem(const std::string& rs) {
  // The EPSG code is the last run of digits after "EPSG".
  const std::string upper = ToUpper(rs);
  const size_t e = upper.find("EPSG");
  if (e == std::string::npos) return "";
  size_t end = upper.size();
  while (end > e && !std::isdigit(static_cast<unsigned char>(upper[end - 1]))) --end;
  size_t start = end;
  while (start > e && std::isdigit(static_cast<unsigned char>(upper[start - 1]))) --start;
  if (start == end) return "";
  return "EPSG:" + upper.substr(start, end - start);
}

absl::StatusOr<CityModel> ReadCityJson(std::istream& in, const CityJsonOptions& options) {
  std::string text;
  char block[1 << 16];
  while (in.read(block, sizeof(block)) || in.gcount() > 0) {
    text.append(block, static_cast<size_t>(in.gcount()));
    if (text.size() > kMaxDocumentBytes) return absl::InvalidArgumentError("CityJSON larger than 2 GiB");
  }
  if (StripWhitespace(text).empty()) return absl::InvalidArgumentError("empty CityJSON document");
  CityModel model;
  // CityJSONSeq: several JSON documents, one per line.
  const size_t first_nl = text.find('\n');
  const bool seq = first_nl != std::string::npos &&
                   text.find("\"CityJSONFeature\"", first_nl) != std::string::npos;
  if (!seq) {
    ASSIGN_OR_RETURN(const Json doc, Parse(text, "document"));
    RETURN_IF_ERROR(CheckHeader(doc, &model));
    ASSIGN_OR_RETURN(const Transform t, ReadTransform(doc));
    ASSIGN_OR_RETURN(const auto vertices, ReadVertices(doc, t, "$"));
    model.vertex_count = static_cast<int64_t>(vertices.size());
    if (!doc.contains("CityObjects")) return absl::InvalidArgumentError("no \"CityObjects\"");
    RETURN_IF_ERROR(ReadObjects(doc["CityObjects"], vertices, options, "CityObjects", &model));
    return model;
  }
  size_t line_no = 0;
  Transform t;
  size_t pos = 0;
  while (pos < text.size()) {
    size_t nl = text.find('\n', pos);
    if (nl == std::string::npos) nl = text.size();
    const std::string line = text.substr(pos, nl - pos);
    pos = nl + 1;
    ++line_no;
    if (StripWhitespace(line).empty()) continue;
    ASSIGN_OR_RETURN(const Json doc, Parse(line, StrCat("line ", line_no)));
    if (line_no == 1) {
      RETURN_IF_ERROR(CheckHeader(doc, &model));
      ASSIGN_OR_RETURN(t, ReadTransform(doc));
      continue;
    }
    if (doc.value("type", "") != "CityJSONFeature") {
      return absl::InvalidArgumentError(StrCat("line ", line_no, ": expected a CityJSONFeature"));
    }
    ASSIGN_OR_RETURN(const auto vertices, ReadVertices(doc, t, StrCat("line ", line_no)));
    model.vertex_count += static_cast<int64_t>(vertices.size());
    if (!doc.contains("CityObjects")) return absl::InvalidArgumentError(StrCat("line ", line_no, ": no CityObjects"));
    RETURN_IF_ERROR(ReadObjects(doc["CityObjects"], vertices, options, StrCat("line ", line_no, ".CityObjects"), &model));
  }
  return model;
}

absl::StatusOr<CityModel> ReadCityJsonFile(const std::string& path, const CityJsonOptions& options) {
  std::ifstream in(path, std::ios::binary);
  if (!in) return absl::NotFoundError(StrCat("cannot open ", path));
  return ReadCityJson(in, options);
}

}  // namespace vantage::io
