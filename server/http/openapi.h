#pragma once

// The documents of the REST face that are generated rather than fetched:
// OGC API - Processes process descriptions (inputs as JSON Schema from the
// job-type descriptions, i.e. the registry's VisitParams tables as
// DescribeJobTypes returns them), the conformance classes, and the OpenAPI
// 3.0 document from the route table plus those schemas (docs/rest.md).
// Pure functions of their arguments; thread safe.

#include <nlohmann/json.hpp>

#include "vantage/v1/job.pb.h"

namespace vantage::server::http {

// The OGC conformance class URIs the REST face implements.
nlohmann::json ConformanceClasses();

// JSON Schema of one param: type, default, unit (x-unit), range
// (minimum/maximum, exclusive bounds), enum choices, description.
nlohmann::json ParamSchema(const v1::ParamDescription& param);

// /processes entry (OGC processSummary) and /processes/{id} (process).
nlohmann::json ProcessSummary(const v1::JobTypeDescription& type);
nlohmann::json ProcessDocument(const v1::JobTypeDescription& type);

// ["json", "csv", "qgc-plan", ...]: every ExportMission format as ?f= takes
// it.
nlohmann::json MissionFormatNames();

// OpenAPI 3.0 of every route; with `types`, the execute request of each
// process with its inputs' schemas.
nlohmann::json OpenApiDocument(const v1::DescribeJobTypesResponse* types);

}  // namespace vantage::server::http
