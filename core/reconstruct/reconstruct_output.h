#pragma once

// The per-view and per-sample artifacts of a reconstruct job (issue 9
// outputs): "views.json" and "samples.csv". Positions in the planning CRS
// (the scene's, for a projected scene), metres; angles in degrees.

#include <string>

#include "core/reconstruct/reconstruct_pipeline.h"

namespace vantage::reconstruct {

const char* ViewSourceName(viewpoints::ViewSource s);    // "normal", ...
const char* SampleStateName(visibility::SampleState s);  // "target", ...

// {"crs": ..., "views": [{"index", "x", "y", "z", "heading_deg" (clockwise
// from grid north), "gimbal_pitch_deg" (-90 nadir), "source",
// "anchor_sample", "uav", "order" (in its drone's mission), "seen": [sample
// indices]}], "prior_views": [...]} — views in selection order.
std::string ViewsJson(const ReconstructResult& r, const std::string& crs);

// Header "index,x,y,z,nx,ny,nz,facet,state,counted_views,semi_major_m";
// semi_major_m empty where fewer than two views count.
std::string SamplesCsv(const ReconstructResult& r);

}  // namespace vantage::reconstruct
