#pragma once

// PROJ helpers shared by core/geo's implementation files only (not a public
// header: it exposes proj.h). Thread safety: a context and everything made
// from it belong to one thread.

#include <proj.h>

#include <memory>
#include <string>
#include <string_view>

#include "absl/status/statusor.h"

namespace vantage::geo::proj_internal {

struct ContextDeleter {
  void operator()(PJ_CONTEXT* c) const { proj_context_destroy(c); }
};
struct PjDeleter {
  void operator()(PJ* p) const { proj_destroy(p); }
};
using ContextPtr = std::unique_ptr<PJ_CONTEXT, ContextDeleter>;
using PjPtr = std::unique_ptr<PJ, PjDeleter>;

// A context that never reaches the network and logs nothing.
ContextPtr NewContext();
// A CRS object from "EPSG:<code>" or a WKT/PROJJSON text; InvalidArgument
// for LOCAL, unreadable text or a non-CRS object.
absl::StatusOr<PjPtr> ParseCrs(PJ_CONTEXT* ctx, std::string_view crs);
// The CRS without a WKT1 TOWGS84 binding.
PjPtr Unbound(PJ_CONTEXT* ctx, PjPtr pj);
// The horizontal component: the first of a compound CRS, unbound.
PjPtr HorizontalPart(PJ_CONTEXT* ctx, PjPtr pj);
// The vertical component, or null.
PjPtr VerticalPart(PJ_CONTEXT* ctx, PjPtr pj);
// A transformation, axis order east/north (lon/lat); null if none.
PjPtr NewTransform(PJ_CONTEXT* ctx, const PJ* source, const PJ* target);
// The object's name, bounded for messages.
std::string NameOf(const PJ* pj);

}  // namespace vantage::geo::proj_internal
