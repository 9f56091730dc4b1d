#pragma once

// A PNG decoded with Cairo's own reader, for tests that check what a viewer
// of a rendered preview would see (tests/core/report, tests/integration).

#include <cairo.h>

#include <cstdint>
#include <cstdlib>
#include <cstring>
#include <string>

namespace vantage::testing {

struct Pixel {
  uint8_t r = 0, g = 0, b = 0;
};

inline bool PixelNear(const Pixel& a, uint8_t r, uint8_t g, uint8_t b,
                      int tol) {
  return std::abs(a.r - r) <= tol && std::abs(a.g - g) <= tol &&
         std::abs(a.b - b) <= tol;
}

class PngImage {
 public:
  explicit PngImage(const std::string& png) {
    struct Cursor {
      const std::string* data;
      size_t at = 0;
    } cursor{&png};
    surface_ = cairo_image_surface_create_from_png_stream(
        [](void* closure, unsigned char* out, unsigned int length) {
          auto* c = static_cast<Cursor*>(closure);
          if (c->at + length > c->data->size()) return CAIRO_STATUS_READ_ERROR;
          std::memcpy(out, c->data->data() + c->at, length);
          c->at += length;
          return CAIRO_STATUS_SUCCESS;
        },
        &cursor);
  }
  ~PngImage() { cairo_surface_destroy(surface_); }
  PngImage(const PngImage&) = delete;
  PngImage& operator=(const PngImage&) = delete;

  bool ok() const {
    return cairo_surface_status(surface_) == CAIRO_STATUS_SUCCESS;
  }
  int width() const { return cairo_image_surface_get_width(surface_); }
  int height() const { return cairo_image_surface_get_height(surface_); }
  // Every pixel a preview draws is opaque, so premultiplication is moot.
  Pixel At(int x, int y) const {
    const unsigned char* row = cairo_image_surface_get_data(surface_) +
                               y * cairo_image_surface_get_stride(surface_);
    uint32_t px;
    std::memcpy(&px, row + 4 * x, 4);
    return {static_cast<uint8_t>((px >> 16) & 0xFF),
            static_cast<uint8_t>((px >> 8) & 0xFF),
            static_cast<uint8_t>(px & 0xFF)};
  }
  // Pixels within `tol` of (r, g, b).
  int Count(uint8_t r, uint8_t g, uint8_t b, int tol) const {
    if (!ok()) return 0;
    int n = 0;
    for (int y = 0; y < height(); ++y) {
      for (int x = 0; x < width(); ++x) n += PixelNear(At(x, y), r, g, b, tol);
    }
    return n;
  }

 private:
  cairo_surface_t* surface_ = nullptr;
};

}  // namespace vantage::testing
