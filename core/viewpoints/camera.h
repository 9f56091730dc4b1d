#pragma once

#include <Eigen/Core>

#include "absl/status/status.h"
#include "core/common/params.h"

namespace vantage::viewpoints {

// A pinhole frame camera. SI units; defaults are the DJI Phantom 4 Pro V2
// (8.8 mm, 2.41 um pixels, 5472 x 3648) used in paper 000.
struct CameraModel {
  double focal_length_m = 8.8e-3;
  double pixel_size_m = 2.41e-6;
  int width_px = 5472;  // along the image x axis (across track at heading 0)
  int height_px = 3648;

  double SensorWidthM() const { return width_px * pixel_size_m; }
  double SensorHeightM() const { return height_px * pixel_size_m; }
  // Ground sampling distance at distance `h`, metres per pixel.
  double GsdAt(double h) const { return h * pixel_size_m / focal_length_m; }
  // Paper 000 eq. (1): H_max = GSD * f / pixel size.
  double MaxHeightForGsd(double gsd) const {
    return gsd * focal_length_m / pixel_size_m;
  }
  // Nadir footprint (width, height) at distance `h`, metres.
  Eigen::Vector2d FootprintAt(double h) const {
    return {h * SensorWidthM() / focal_length_m,
            h * SensorHeightM() / focal_length_m};
  }
  // Half field of view along x / y, radians.
  double HalfFovX() const;
  double HalfFovY() const;

  template <typename V>
  void VisitParams(V& v) {
    v.Double("focal_length_mm", focal_length_m,
             {.unit = "mm",
              .scale = 1e-3,
              .min = 1,
              .max = 500,
              .help = "camera focal length"});
    v.Double("pixel_size_um", pixel_size_m,
             {.unit = "um",
              .scale = 1e-6,
              .min = 0.1,
              .max = 100,
              .help = "sensor pixel pitch"});
    v.Int("image_width_px", width_px,
          {.unit = "px", .min = 16, .max = 100000, .help = "image width"});
    v.Int("image_height_px", height_px,
          {.unit = "px", .min = 16, .max = 100000, .help = "image height"});
  }
  absl::Status Validate() const { return params::ValidateParams(*this); }
};

}  // namespace vantage::viewpoints
