#include "server/http/openapi.h"

#include <cctype>
#include <cstdlib>
#include <string>
#include <string_view>

#include "vantage/v1/mission.pb.h"

namespace vantage::server::http {

using Json = nlohmann::json;

namespace {

constexpr char kConf[] =
    "http://www.opengis.net/spec/ogcapi-processes-1/1.0/conf/";

// A number of a range or default as text ("0.05", "1e7"); nullopt if not.
std::optional<double> Number(std::string_view text) {
  std::string s(text);
  while (!s.empty() && std::isspace(static_cast<unsigned char>(s.front()))) {
    s.erase(s.begin());
  }
  while (!s.empty() && std::isspace(static_cast<unsigned char>(s.back()))) {
    s.pop_back();
  }
  if (s.empty()) return std::nullopt;
  char* end = nullptr;
  const double v = std::strtod(s.c_str(), &end);
  if (end != s.c_str() + s.size()) return std::nullopt;
  return v;
}

Json Vec3Schema() {
  return {{"oneOf",
           Json::array({{{"type", "object"},
                         {"properties",
                          {{"x", {{"type", "number"}}},
                           {"y", {{"type", "number"}}},
                           {"z", {{"type", "number"}}}}},
                         {"required", {"x", "y", "z"}}},
                        {{"type", "array"},
                         {"items", {{"type", "number"}}},
                         {"minItems", 3},
                         {"maxItems", 3}},
                        {{"type", "string"}, {"description", "\"x,y,z\""}}})}};
}

// Bounds from "[0.05, 10]" / "(0, 3600]" into `schema` (for a list: its
// items).
void ApplyRange(std::string_view range, Json* schema) {
  if (range.size() < 5) return;
  const char open = range.front();
  const char close = range.back();
  const size_t comma = range.find(',');
  if ((open != '[' && open != '(') || (close != ']' && close != ')') ||
      comma == std::string_view::npos) {
    return;
  }
  if (auto lo = Number(range.substr(1, comma - 1))) {
    (*schema)[open == '[' ? "minimum" : "exclusiveMinimum"] = *lo;
  }
  if (auto hi = Number(range.substr(comma + 1, range.size() - comma - 2))) {
    (*schema)[close == ']' ? "maximum" : "exclusiveMaximum"] = *hi;
  }
}

Json Fix30(Json schema) {
  // OpenAPI 3.0's schema dialect spells exclusive bounds as booleans next
  // to minimum/maximum (JSON Schema 2019+ as numbers, as the OGC process
  // description uses).
  if (schema.contains("exclusiveMinimum")) {
    schema["minimum"] = schema["exclusiveMinimum"];
    schema["exclusiveMinimum"] = true;
  }
  if (schema.contains("exclusiveMaximum")) {
    schema["maximum"] = schema["exclusiveMaximum"];
    schema["exclusiveMaximum"] = true;
  }
  for (const char* key : {"items", "oneOf"}) {
    if (!schema.contains(key)) continue;
    if (schema[key].is_array()) {
      for (auto& s : schema[key]) s = Fix30(s);
    } else {
      schema[key] = Fix30(schema[key]);
    }
  }
  return schema;
}

Json ScenesInput(const v1::JobTypeDescription& t) {
  int required = 0;
  std::string roles;
  for (const auto& r : t.scene_roles()) {
    if (!r.optional()) ++required;
    if (!roles.empty()) roles += "; ";
    roles +=
        r.name() + (r.optional() ? " (optional)" : "") + ": " + r.description();
  }
  return {{"title", "scenes"},
          {"description", "scene ids (POST /scenes), one per role: " + roles},
          {"minOccurs", 1},
          {"maxOccurs", 1},
          {"schema",
           {{"type", "array"},
            {"items", {{"type", "string"}}},
            {"minItems", required},
            {"maxItems", t.scene_roles_size()}}}};
}

Json LabelsInput() {
  return {
      {"title", "labels"},
      {"description",
       "the caller's own keys (work-order ids, ...): at most 32, keys "
       "1-63 characters of [a-z0-9_.-]"},
      {"minOccurs", 0},
      {"maxOccurs", 1},
      {"schema",
       {{"type", "object"}, {"additionalProperties", {{"type", "string"}}}}}};
}

}  // namespace

Json ConformanceClasses() {
  Json out = Json::array();
  for (const char* c : {"core", "ogc-process-description", "json", "oas30",
                        "job-list", "dismiss"}) {
    out.push_back(std::string(kConf) + c);
  }
  return out;
}

Json ParamSchema(const v1::ParamDescription& p) {
  Json s;
  const std::string& type = p.type();
  Json* bounded = &s;
  if (type == "double") {
    s["type"] = "number";
  } else if (type == "int" || type == "uint64") {
    s["type"] = "integer";
    if (type == "uint64") s["minimum"] = 0;
  } else if (type == "bool") {
    s["type"] = "boolean";
  } else if (type == "enum") {
    s["type"] = "string";
    s["enum"] = p.choices();
  } else if (type == "vec3") {
    s = Vec3Schema();
  } else if (type == "vec3_list") {
    s = {{"oneOf", Json::array({{{"type", "array"}, {"items", Vec3Schema()}},
                                {{"type", "string"},
                                 {"description", "\"x,y,z;x,y,z\""}}})}};
  } else if (type == "double_list") {
    s = {{"type", "array"}, {"items", {{"type", "number"}}}};
    bounded = &s["items"];
  } else if (type == "class_list") {
    s = {{"type", "array"},
         {"items", {{"type", "integer"}, {"minimum", 0}, {"maximum", 255}}}};
  } else {
    s["type"] = "string";
  }
  ApplyRange(p.range(), bounded);
  const std::string& def = p.default_value();
  if (type == "double" || type == "int" || type == "uint64") {
    if (auto v = Number(def)) {
      if (type == "double") {
        s["default"] = *v;
      } else {
        s["default"] = static_cast<int64_t>(*v);
      }
    }
  } else if (type == "bool") {
    if (def == "true" || def == "false") s["default"] = def == "true";
  } else if (type == "enum") {
    if (!def.empty()) s["default"] = def;
  }
  if (!p.unit().empty()) s["x-unit"] = p.unit();
  if (!p.description().empty()) s["description"] = p.description();
  return s;
}

Json ProcessSummary(const v1::JobTypeDescription& t) {
  return {
      {"id", t.name()},
      {"title", t.title()},
      {"description", t.description()},
      {"version", "1.0.0"},
      {"jobControlOptions", {"async-execute", "dismiss"}},
      {"outputTransmission", {"value", "reference"}},
      {"links", Json::array({{{"href", "/processes/" + t.name()},
                              {"rel", "self"},
                              {"type", "application/json"}},
                             {{"href", "/processes/" + t.name() + "/execution"},
                              {"rel",
                               "http://www.opengis.net/def/rel/ogc/1.0/"
                               "execute"},
                              {"type", "application/json"}}})}};
}

Json ProcessDocument(const v1::JobTypeDescription& t) {
  Json doc = ProcessSummary(t);
  Json inputs = Json::object();
  inputs["scenes"] = ScenesInput(t);
  inputs["labels"] = LabelsInput();
  // A JSON object has no order (and ours prints sorted), so `x-order`
  // carries the registry's: related params stay together in a form.
  int order = 0;
  for (const auto& p : t.params()) {
    inputs[p.name()] = {{"title", p.name()},  {"description", p.description()},
                        {"minOccurs", 0},     {"maxOccurs", 1},
                        {"x-order", order++}, {"schema", ParamSchema(p)}};
  }
  doc["inputs"] = inputs;
  doc["outputs"] = {
      {"summary",
       {{"title", "summary"},
        {"description",
         "the job's result (vantage.v1.JobResult as proto3 JSON)"},
        {"schema",
         {{"type", "object"}, {"contentMediaType", "application/json"}}}}},
      {"missions",
       {{"title", "missions"},
        {"description",
         "one mission per drone: GET /jobs/{jobId}/missions/{uav}?f=" +
             MissionFormatNames().dump()},
        {"schema",
         {{"type", "string"}, {"contentMediaType", "application/json"}}}}},
      {"artifacts",
       {{"title", "artifacts"},
        {"description",
         "files the job wrote (rois.geojson, views.json, ...): GET "
         "/jobs/{jobId}/artifacts/{name}"},
        {"schema", {{"type", "string"}}}}}};
  return doc;
}

Json MissionFormatNames() {
  Json out = Json::array();
  const auto* e = v1::MissionFormat_descriptor();
  const std::string prefix = "MISSION_FORMAT_";
  for (int i = 0; i < e->value_count(); ++i) {
    const std::string& name = e->value(i)->name();
    if (e->value(i)->number() == 0) continue;
    std::string choice = name.substr(prefix.size());
    for (char& c : choice) {
      c = c == '_' ? '-' : static_cast<char>(std::tolower(c));
    }
    out.push_back(choice);
  }
  return out;
}

namespace {

struct RouteDoc {
  const char* method;
  const char* path;
  const char* id;
  const char* summary;
  const char* ok;     // success status
  const char* media;  // success media type
};

// Every route of gateway.cc's Route(), in its order.
constexpr RouteDoc kRoutes[] = {
    {"get", "/", "getLandingPage",
     "landing page (a browser gets the dashboard)", "200", "application/json"},
    {"get", "/conformance", "getConformance", "conformance classes", "200",
     "application/json"},
    {"get", "/openapi.json", "getOpenApi", "this document", "200",
     "application/vnd.oai.openapi+json;version=3.0"},
    {"get", "/processes", "getProcesses", "processes (job types)", "200",
     "application/json"},
    {"get", "/processes/{processID}", "getProcessDescription",
     "a process: inputs as JSON Schema from the param tables", "200",
     "application/json"},
    {"post", "/processes/{processID}/execution", "execute",
     "start a job (asynchronous: 201 and Location)", "201", "application/json"},
    {"get", "/jobs", "getJobs",
     "jobs, paged (limit, page), filtered by status, processID and label",
     "200", "application/json"},
    {"get", "/jobs/{jobID}", "getStatus", "a job's statusInfo", "200",
     "application/json"},
    {"delete", "/jobs/{jobID}", "dismiss",
     "cancel a queued or running job; delete a finished one", "200",
     "application/json"},
    {"get", "/jobs/{jobID}/results", "getResult", "a successful job's results",
     "200", "application/json"},
    {"get", "/jobs/{jobID}/events", "getEvents",
     "the job's events as Server-Sent Events (Last-Event-ID or ?after= "
     "resumes)",
     "200", "text/event-stream"},
    {"get", "/jobs/{jobID}/missions/{uav}", "getMission",
     "a drone's mission file (?f=format, part, firmware, gimbal_command, "
     "dji_height_mode)",
     "200", "application/octet-stream"},
    {"get", "/jobs/{jobID}/preview.png", "getPreview",
     "a PNG plot of footprints, ROIs, viewpoints and every drone's route "
     "(?width, height in pixels)",
     "200", "image/png"},
    {"get", "/jobs/{jobID}/artifacts/{name}", "getArtifact",
     "a file the job wrote", "200", "application/octet-stream"},
    {"get", "/scenes", "getScenes", "scenes, newest first, paged", "200",
     "application/json"},
    {"post", "/scenes", "uploadScene",
     "upload a scene: the body is the file, streamed (?kind, crs, format, "
     "name; Idempotency-Key)",
     "201", "application/json"},
    {"get", "/scenes/{sceneID}", "getScene", "a scene", "200",
     "application/json"},
    {"delete", "/scenes/{sceneID}", "deleteScene", "delete a scene", "204", ""},
    {"get", "/scenes/{sceneID}/footprints", "getSceneFootprints",
     "the scene's footprints as a GeoJSON FeatureCollection in the scene CRS "
     "(named crs member; ?limit features 1..20000, ?simplify metres 0..100)",
     "200", "application/geo+json"},
};

// GET /jobs's query: status and processID are OGC arrays (a,b or the
// parameter repeated).
Json JobsQuery() {
  const auto array = [](const char* name, Json items, const char* what) {
    return Json{{"name", name},
                {"in", "query"},
                {"required", false},
                {"style", "form"},
                {"explode", true},
                {"description", what},
                {"schema", {{"type", "array"}, {"items", std::move(items)}}}};
  };
  return Json::array(
      {array("status",
             {{"type", "string"},
              {"enum",
               {"accepted", "running", "successful", "failed", "dismissed"}}},
             "jobs in any of these statuses (status=accepted,running or "
             "status repeated)"),
       array("processID", {{"type", "string"}},
             "jobs of any of these processes"),
       array("label", {{"type", "string"}}, "key=value; every one must match"),
       {{"name", "limit"},
        {"in", "query"},
        {"schema", {{"type", "integer"}, {"minimum", 1}, {"maximum", 1000}}}},
       {{"name", "page"}, {"in", "query"}, {"schema", {{"type", "string"}}}}});
}

// statusInfo (OGC) with vantage's members.
Json StatusInfoSchema() {
  return {{"type", "object"},
          {"required", {"jobID", "status", "type"}},
          {"properties",
           {{"jobID", {{"type", "string"}}},
            {"processID", {{"type", "string"}}},
            {"type", {{"type", "string"}, {"enum", {"process"}}}},
            {"status",
             {{"type", "string"},
              {"enum",
               {"accepted", "running", "successful", "failed", "dismissed"}}}},
            {"message", {{"type", "string"}}},
            {"progress",
             {{"type", "integer"},
              {"minimum", 0},
              {"maximum", 100},
              {"description",
               "over the whole job (the server's Progress.overall); 100 only "
               "once successful"}}},
            {"stage", {{"type", "string"}}},
            {"inputs",
             {{"type", "object"},
              {"description",
               "GET /jobs/{jobID} only: the submitted scenes and params "
               "that were set, in the shape of an execute request's "
               "inputs (POST them back to run the job again)"}}},
            {"links", {{"type", "array"}}}}}};
}

Json PathParams(std::string_view path) {
  Json out = Json::array();
  size_t i = 0;
  while ((i = path.find('{', i)) != std::string_view::npos) {
    const size_t j = path.find('}', i);
    out.push_back({{"name", std::string(path.substr(i + 1, j - i - 1))},
                   {"in", "path"},
                   {"required", true},
                   {"schema", {{"type", "string"}}}});
    i = j;
  }
  return out;
}

}  // namespace

Json OpenApiDocument(const v1::DescribeJobTypesResponse* types) {
  Json paths = Json::object();
  const Json problem = {
      {"description", "problem details (RFC 7807)"},
      {"content",
       {{"application/problem+json",
         {{"schema", {{"$ref", "#/components/schemas/problem"}}}}}}}};
  for (const RouteDoc& r : kRoutes) {
    Json op = {{"operationId", r.id}, {"summary", r.summary}};
    Json params = PathParams(r.path);
    if (!params.empty()) op["parameters"] = params;
    Json ok = {{"description", r.summary}};
    if (*r.media != '\0') {
      ok["content"] = {{r.media, Json::object()}};
    }
    op["responses"] = {{r.ok, ok}, {"default", problem}};
    if (std::string_view(r.id) == "execute") {
      op["requestBody"] = {
          {"required", true},
          {"content",
           {{"application/json",
             {{"schema", {{"$ref", "#/components/schemas/execute"}}}}}}}};
    }
    paths[r.path][r.method] = op;
  }
  Json schemas = {{"problem",
                   {{"type", "object"},
                    {"properties",
                     {{"type", {{"type", "string"}}},
                      {"title", {{"type", "string"}}},
                      {"status", {{"type", "integer"}}},
                      {"detail", {{"type", "string"}}},
                      {"reason", {{"type", "string"}}},
                      {"violations", {{"type", "array"}}}}}}},
                  {"execute",
                   {{"type", "object"},
                    {"required", {"inputs"}},
                    {"properties", {{"inputs", {{"type", "object"}}}}}}}};
  paths["/jobs"]["get"]["parameters"] = JobsQuery();
  schemas["statusInfo"] = StatusInfoSchema();
  paths["/jobs/{jobID}"]["get"]["responses"]["200"]["content"]
       ["application/json"]["schema"] = {
           {"$ref", "#/components/schemas/statusInfo"}};
  if (types != nullptr) {
    // One execute path and request schema per process, with its inputs.
    for (const auto& t : types->job_types()) {
      Json props = Json::object();
      props["scenes"] = ScenesInput(t)["schema"];
      props["labels"] = LabelsInput()["schema"];
      for (const auto& p : t.params()) props[p.name()] = Fix30(ParamSchema(p));
      const std::string name = "execute-" + t.name();
      schemas[name] = {{"type", "object"},
                       {"required", {"inputs"}},
                       {"properties",
                        {{"inputs",
                          {{"type", "object"},
                           {"required", {"scenes"}},
                           {"additionalProperties", false},
                           {"properties", props}}}}}};
      Json op = paths["/processes/{processID}/execution"]["post"];
      op["operationId"] = "execute-" + t.name();
      op.erase("parameters");
      op["summary"] = "start a " + t.name() + " job: " + t.title();
      op["requestBody"]["content"]["application/json"]["schema"] = {
          {"$ref", "#/components/schemas/" + name}};
      paths["/processes/" + t.name() + "/execution"]["post"] = op;
    }
  }
  return {
      {"openapi", "3.0.3"},
      {"info",
       {{"title", "vantage REST / OGC API - Processes"},
        {"version", "1.0.0"},
        {"description", "The vantage.v1 gRPC API over HTTP (docs/rest.md)"}}},
      {"paths", paths},
      {"components",
       {{"schemas", schemas},
        {"securitySchemes",
         {{"bearer", {{"type", "http"}, {"scheme", "bearer"}}}}}}},
      {"security", Json::array({{{"bearer", Json::array()}}})}};
}

}  // namespace vantage::server::http
