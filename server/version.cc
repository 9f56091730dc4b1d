#include "server/version.h"

#ifndef VANTAGE_VERSION
#define VANTAGE_VERSION "unknown"
#endif
#ifndef VANTAGE_BUILD
#define VANTAGE_BUILD "unknown"
#endif

namespace vantage::server {

std::string VersionString() { return VANTAGE_VERSION; }
std::string BuildString() { return VANTAGE_BUILD; }

}  // namespace vantage::server
