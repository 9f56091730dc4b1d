#include "core/viewpoints/camera.h"

#include <cmath>

namespace vantage::viewpoints {

double CameraModel::HalfFovX() const {
  return std::atan(0.5 * SensorWidthM() / focal_length_m);
}
double CameraModel::HalfFovY() const {
  return std::atan(0.5 * SensorHeightM() / focal_length_m);
}

}  // namespace vantage::viewpoints
