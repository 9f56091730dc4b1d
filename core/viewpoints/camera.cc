#include "core/viewpoints/camera.h"

#include <cmath>

namespace vantage::viewpoints {

double CameraModel::HalfFovX() const { return std::atan(0.5 * SensorWidthM() / focal_length_m); }
double CameraModel::HalfFovY() const { return std::atan(0.5 * SensorHeightM() / focal_length_m); }

absl::Status CameraModel::Validate() const {
  if (!(focal_length_m > 0 && focal_length_m < 1)) return absl::InvalidArgumentError("focal length must be in (0, 1) m");
  if (!(pixel_size_m > 0 && pixel_size_m < 1e-3)) return absl::InvalidArgumentError("pixel size must be in (0, 1) mm");
  if (width_px < 16 || height_px < 16 || width_px > 100000 || height_px > 100000) {
    return absl::InvalidArgumentError("image size must be 16..100000 pixels per side");
  }
  return absl::OkStatus();
}

}  // namespace vantage::viewpoints
