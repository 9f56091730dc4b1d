#pragma once

// Box-shaped LoD2 buildings (tests/support/boxes.h) as a CityJSON 2.0
// document with roof, wall and ground semantics: the synthetic city model
// of the repair tests and of bench/district_bench (one helper, not a copy
// in each).

#include <sstream>
#include <string>
#include <vector>

#include "tests/support/boxes.h"

namespace vantage::testing {

// Building i is "b<i>": one LoD 2.2 solid of 6 faces (ground, roof, four
// walls) over the box's plan from lo.z() to hi.z(). Coordinates are
// written with 10 significant digits (centimetres at RD New's 6-digit
// eastings).
inline std::string BoxesCityJson(const std::vector<Box>& boxes) {
  std::ostringstream v, o;
  v.precision(10);
  int base = 0;
  for (size_t i = 0; i < boxes.size(); ++i) {
    const Box& b = boxes[i];
    for (int k = 0; k < 8; ++k) {
      const double x =
          (k == 1 || k == 2 || k == 5 || k == 6) ? b.hi.x() : b.lo.x();
      const double y =
          (k == 2 || k == 3 || k == 6 || k == 7) ? b.hi.y() : b.lo.y();
      const double z = k >= 4 ? b.hi.z() : b.lo.z();
      v << (base + k ? "," : "") << "[" << x << "," << y << "," << z << "]";
    }
    const auto q = [&](int a, int c, int d, int e) {
      std::ostringstream s;
      s << "[[" << base + a << "," << base + c << "," << base + d << ","
        << base + e << "]]";
      return s.str();
    };
    o << (i ? "," : "") << "\"b" << i
      << "\":{\"type\":\"Building\",\"geometry\":[{\"type\":\"Solid\",\"lod\":"
         "\"2.2\","
      << "\"boundaries\":[[" << q(0, 3, 2, 1) << "," << q(4, 5, 6, 7) << ","
      << q(0, 1, 5, 4) << "," << q(1, 2, 6, 5) << "," << q(2, 3, 7, 6) << ","
      << q(3, 0, 4, 7) << "]],"
      << "\"semantics\":{\"surfaces\":[{\"type\":\"GroundSurface\"},{\"type\":"
         "\"RoofSurface\"},"
      << "{\"type\":\"WallSurface\"}],\"values\":[[0,1,2,2,2,2]]}}]}";
    base += 8;
  }
  return "{\"type\":\"CityJSON\",\"version\":\"2.0\",\"vertices\":[" + v.str() +
         "],\"CityObjects\":{" + o.str() + "}}";
}

}  // namespace vantage::testing
