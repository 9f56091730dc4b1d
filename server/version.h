#pragma once

#include <string>

namespace vantage::server {

// "0.2.0": the CMake project version.
std::string VersionString();
// "<git revision> <build type>", fixed at configure time.
std::string BuildString();

}  // namespace vantage::server
