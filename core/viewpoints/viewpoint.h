#pragma once

// A camera pose to fly to: the vocabulary shared by the planners in
// viewpoints/ and the visibility test in visibility/ (which sits below the
// planners and includes only this header and camera.h from here).

#include <Eigen/Core>

namespace vantage::viewpoints {

struct Viewpoint {
  Eigen::Vector3d position = Eigen::Vector3d::Zero();  // scene CRS, metres
  // Mission heading, radians clockwise from grid north: the image's y axis
  // points that way, its x (long) axis to the right; at 0, x is east.
  double heading_rad = 0;
  double pitch_rad = -1.5707963267948966;  // nadir
  int cluster = -1;
  // Outside the keep range but restored because it faces a steep roof.
  bool kept_for_inclined_roof = false;
};

}  // namespace vantage::viewpoints
