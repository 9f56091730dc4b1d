// The pure parts of the REST face (server/http/gateway.h, openapi.h): the
// OGC status and progress of a job, the gRPC -> HTTP status table and the
// JSON Schema / OpenAPI generated from job-type descriptions.

#include <gtest/gtest.h>

#include "server/http/footprints_geojson.h"
#include "server/http/gateway.h"
#include "server/http/openapi.h"

namespace vantage::server::http {
namespace {

TEST(RestGatewayTest, OgcStatusOfEveryState) {
  EXPECT_EQ(OgcStatus(v1::JOB_STATE_QUEUED), "accepted");
  EXPECT_EQ(OgcStatus(v1::JOB_STATE_RUNNING), "running");
  EXPECT_EQ(OgcStatus(v1::JOB_STATE_SUCCEEDED), "successful");
  EXPECT_EQ(OgcStatus(v1::JOB_STATE_FAILED), "failed");
  EXPECT_EQ(OgcStatus(v1::JOB_STATE_CANCELLED), "dismissed");
  EXPECT_EQ(OgcStatus(v1::JOB_STATE_UNSPECIFIED), "");
}

TEST(RestGatewayTest, ProgressOverTheWholeJob) {
  v1::Job job;
  job.set_type(v1::JOB_TYPE_ROUTE);
  job.set_state(v1::JOB_STATE_QUEUED);
  EXPECT_EQ(OverallProgress(job), 0);
  job.set_state(v1::JOB_STATE_RUNNING);
  job.mutable_progress()->set_stage("route");
  job.mutable_progress()->set_fraction(0.5);
  job.mutable_progress()->set_overall(0.423);
  EXPECT_EQ(OverallProgress(job), 42);
  // The server's 0.99 cap is 99, and 100 needs success whatever it sends.
  job.mutable_progress()->set_overall(0.99);
  EXPECT_EQ(OverallProgress(job), 99);
  job.mutable_progress()->set_overall(1.0);
  EXPECT_EQ(OverallProgress(job), 99);
  job.mutable_progress()->set_overall(-3);
  EXPECT_EQ(OverallProgress(job), 0);
  job.set_state(v1::JOB_STATE_SUCCEEDED);
  EXPECT_EQ(OverallProgress(job), 100);
  job.set_state(v1::JOB_STATE_FAILED);
  job.mutable_progress()->set_overall(0.5);
  EXPECT_EQ(OverallProgress(job), 50);
}

TEST(RestGatewayTest, HttpStatusOfGrpcCodes) {
  EXPECT_EQ(HttpStatusOf(grpc::StatusCode::INVALID_ARGUMENT), 400u);
  EXPECT_EQ(HttpStatusOf(grpc::StatusCode::UNAUTHENTICATED), 401u);
  EXPECT_EQ(HttpStatusOf(grpc::StatusCode::PERMISSION_DENIED), 403u);
  EXPECT_EQ(HttpStatusOf(grpc::StatusCode::NOT_FOUND), 404u);
  EXPECT_EQ(HttpStatusOf(grpc::StatusCode::FAILED_PRECONDITION), 409u);
  EXPECT_EQ(HttpStatusOf(grpc::StatusCode::ALREADY_EXISTS), 409u);
  EXPECT_EQ(HttpStatusOf(grpc::StatusCode::RESOURCE_EXHAUSTED), 429u);
  EXPECT_EQ(HttpStatusOf(grpc::StatusCode::UNAVAILABLE), 503u);
  EXPECT_EQ(HttpStatusOf(grpc::StatusCode::DEADLINE_EXCEEDED), 504u);
  EXPECT_EQ(HttpStatusOf(grpc::StatusCode::INTERNAL), 500u);
}

v1::ParamDescription Param(std::string name, std::string type, std::string def,
                           std::string range, std::string unit = "") {
  v1::ParamDescription p;
  p.set_name(std::move(name));
  p.set_type(std::move(type));
  p.set_default_value(std::move(def));
  p.set_range(std::move(range));
  p.set_unit(std::move(unit));
  return p;
}

TEST(RestGatewayTest, ParamSchemaFromTheTable) {
  auto d = ParamSchema(Param("time_budget_s", "double", "5", "(0, 3600]", "s"));
  EXPECT_EQ(d["type"], "number");
  EXPECT_EQ(d["default"], 5.0);
  EXPECT_EQ(d["exclusiveMinimum"], 0.0);
  EXPECT_EQ(d["maximum"], 3600.0);
  EXPECT_FALSE(d.contains("minimum"));
  EXPECT_EQ(d["x-unit"], "s");
  auto i = ParamSchema(Param("uav_count", "int", "1", "[1, 64]"));
  EXPECT_EQ(i["type"], "integer");
  EXPECT_EQ(i["default"], 1);
  EXPECT_EQ(i["minimum"], 1.0);
  EXPECT_EQ(i["maximum"], 64.0);
  auto b = ParamSchema(Param("return_to_takeoff", "bool", "true", ""));
  EXPECT_EQ(b["type"], "boolean");
  EXPECT_EQ(b["default"], true);
  auto e = Param("solver", "enum", "default", "");
  e.add_choices("default");
  e.add_choices("ga");
  auto es = ParamSchema(e);
  EXPECT_EQ(es["enum"], nlohmann::json({"default", "ga"}));
  EXPECT_EQ(es["default"], "default");
  auto l = ParamSchema(Param("range_m", "double_list", "none", "(0, 1e7]"));
  EXPECT_EQ(l["type"], "array");
  EXPECT_EQ(l["items"]["maximum"], 1e7);
  EXPECT_FALSE(l.contains("default"));
  auto v = ParamSchema(Param("takeoff", "vec3", "none", ""));
  EXPECT_TRUE(v.contains("oneOf"));
  // Malformed ranges add no bounds.
  for (const char* bad : {"", "[1", "1, 2", "[a, b]", "[1; 2]"}) {
    auto s = ParamSchema(Param("x", "double", "", bad));
    EXPECT_FALSE(s.contains("minimum")) << bad;
    EXPECT_FALSE(s.contains("maximum")) << bad;
  }
}

TEST(RestGatewayTest, ProcessDocumentAndOpenApi) {
  v1::DescribeJobTypesResponse types;
  auto* t = types.add_job_types();
  t->set_name("route");
  t->set_title("Fleet route");
  auto* r = t->add_scene_roles();
  r->set_name("waypoints");
  auto* o = t->add_scene_roles();
  o->set_name("obstacles");
  o->set_optional(true);
  *t->add_params() = Param("uav_count", "int", "1", "[1, 64]");
  auto doc = ProcessDocument(*t);
  EXPECT_EQ(doc["id"], "route");
  EXPECT_EQ(doc["inputs"]["scenes"]["schema"]["minItems"], 1);
  EXPECT_EQ(doc["inputs"]["scenes"]["schema"]["maxItems"], 2);
  EXPECT_EQ(doc["inputs"]["uav_count"]["schema"]["maximum"], 64.0);
  auto api = OpenApiDocument(&types);
  EXPECT_EQ(api["openapi"], "3.0.3");
  const auto& props = api["components"]["schemas"]["execute-route"]
                         ["properties"]["inputs"]["properties"];
  EXPECT_EQ(props["uav_count"]["maximum"], 64.0);
  EXPECT_TRUE(api["paths"].contains("/processes/route/execution"));
  // OpenAPI 3.0 spells exclusive bounds as booleans.
  *t->add_params() = Param("t", "double", "5", "(0, 10)");
  auto api2 = OpenApiDocument(&types);
  const auto& tp = api2["components"]["schemas"]["execute-route"]["properties"]
                       ["inputs"]["properties"]["t"];
  EXPECT_EQ(tp["exclusiveMinimum"], true);
  EXPECT_EQ(tp["minimum"], 0.0);
  EXPECT_EQ(tp["exclusiveMaximum"], true);
  EXPECT_EQ(tp["maximum"], 10.0);
  // Without the types (no token) every route is still there.
  EXPECT_TRUE(OpenApiDocument(nullptr)["paths"].contains("/jobs/{jobID}"));
}

TEST(RestGatewayTest, ConformanceAndFormats) {
  const auto c = ConformanceClasses();
  EXPECT_NE(std::find(c.begin(), c.end(),
                      "http://www.opengis.net/spec/ogcapi-processes-1/1.0/"
                      "conf/job-list"),
            c.end());
  const auto f = MissionFormatNames();
  EXPECT_NE(std::find(f.begin(), f.end(), "qgc-plan"), f.end());
  EXPECT_NE(std::find(f.begin(), f.end(), "dji-wpml"), f.end());
  EXPECT_EQ(std::find(f.begin(), f.end(), "unspecified"), f.end());
}

void SetRing(std::initializer_list<std::pair<double, double>> pts,
             v1::PlanRing* r) {
  for (const auto& [x, y] : pts) {
    r->add_x(x);
    r->add_y(y);
  }
}

TEST(FootprintsGeoJsonTest, EveryGeometryClosedRingsAndTheNamedCrs) {
  v1::GetSceneFootprintsResponse r;
  r.set_scene_id("scn-1");
  r.set_crs("EPSG:28992");
  r.set_source(v1::FOOTPRINT_SOURCE_MESH_SILHOUETTE);
  r.set_feature_count(4);
  r.set_total_feature_count(9);
  r.set_truncated(true);
  auto* poly = r.add_footprints();
  poly->set_id("b1");
  poly->set_geometry(v1::FOOTPRINT_GEOMETRY_POLYGON);
  auto* p = poly->add_polygons();
  SetRing({{0, 0}, {4, 0}, {4, 4}, {0, 4}}, p->add_rings());
  SetRing({{1, 1}, {1, 2}, {2, 2}}, p->add_rings());
  auto* multi = r.add_footprints();
  multi->set_id("b2");
  multi->set_geometry(v1::FOOTPRINT_GEOMETRY_POLYGON);
  SetRing({{10, 0}, {11, 0}, {11, 1}}, multi->add_polygons()->add_rings());
  SetRing({{20, 0}, {21, 0}, {21, 1}}, multi->add_polygons()->add_rings());
  auto* line = r.add_footprints();
  line->set_id("path");
  line->set_geometry(v1::FOOTPRINT_GEOMETRY_LINE_STRING);
  SetRing({{0, 0}, {5, 5}, {6, 5}}, line->mutable_path());
  auto* point = r.add_footprints();
  point->set_id("img-1");
  point->set_geometry(v1::FOOTPRINT_GEOMETRY_POINT);
  SetRing({{7, 8}}, point->mutable_path());

  const auto fc = FootprintsGeoJson(r);
  EXPECT_EQ(fc["type"], "FeatureCollection");
  EXPECT_EQ(fc["crs"]["properties"]["name"], "urn:ogc:def:crs:EPSG::28992");
  EXPECT_EQ(fc["source"], "mesh-silhouette");
  EXPECT_EQ(fc["numberReturned"], 4);
  EXPECT_EQ(fc["numberMatched"], 9);
  EXPECT_EQ(fc["truncated"], true);
  EXPECT_EQ(fc["links"][0]["href"], "/scenes/scn-1/footprints");
  ASSERT_EQ(fc["features"].size(), 4u);
  const auto& f0 = fc["features"][0];
  EXPECT_EQ(f0["id"], "b1");
  EXPECT_EQ(f0["properties"]["id"], "b1");
  EXPECT_EQ(f0["properties"]["scene"], "scn-1");
  EXPECT_EQ(f0["geometry"]["type"], "Polygon");
  const auto& rings = f0["geometry"]["coordinates"];
  ASSERT_EQ(rings.size(), 2u);
  EXPECT_EQ(rings[0].size(), 5u);
  EXPECT_EQ(rings[0][0], rings[0][4]);
  EXPECT_EQ(rings[1].size(), 4u);
  EXPECT_EQ(fc["features"][1]["geometry"]["type"], "MultiPolygon");
  EXPECT_EQ(fc["features"][1]["geometry"]["coordinates"].size(), 2u);
  const auto& l = fc["features"][2]["geometry"];
  EXPECT_EQ(l["type"], "LineString");
  EXPECT_EQ(l["coordinates"].size(), 3u);  // open
  const auto& pt = fc["features"][3]["geometry"];
  EXPECT_EQ(pt["type"], "Point");
  EXPECT_EQ(pt["coordinates"], nlohmann::json::parse("[7.0, 8.0]"));

  // A LOCAL scene: "no CRS can be assumed"; ragged x/y lists are cut to
  // the shorter one.
  r.set_crs("LOCAL");
  r.mutable_footprints(2)->mutable_path()->add_x(99);
  const auto local = FootprintsGeoJson(r);
  EXPECT_TRUE(local["crs"].is_null());
  EXPECT_EQ(local["features"][2]["geometry"]["coordinates"].size(), 3u);
}

}  // namespace
}  // namespace vantage::server::http
