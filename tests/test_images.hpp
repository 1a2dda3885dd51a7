#pragma once

#include <cmath>
#include <cstdint>

#include "renderer/image.hpp"

namespace roomcast::test {

// Pictures the image tests encode and decode; the encoders' tests and the
// decoders' both use them, so they live here rather than in either file.

// Sharp, varied pixels: every channel differs between neighbours (alpha too
// when vary_alpha), so a lossless round trip is checked on every byte.
inline render::image pattern(int w, int h, bool vary_alpha = false) {
  render::image img(w, h);
  for (int y = 0; y < h; ++y) {
    for (int x = 0; x < w; ++x) {
      std::uint8_t* p = img.pixel(x, y);
      p[0] = std::uint8_t(x * 37 + y * 11);
      p[1] = std::uint8_t(x * 5 ^ y * 91);
      p[2] = std::uint8_t((x * y) * 13 + 7);
      p[3] = vary_alpha ? std::uint8_t(x + y * 3) : 255;
    }
  }
  return img;
}

// A smooth picture, the kind JPEG is meant for.
inline render::image gradient(int w, int h) {
  render::image img(w, h);
  for (int y = 0; y < h; ++y) {
    for (int x = 0; x < w; ++x) {
      std::uint8_t* p = img.pixel(x, y);
      p[0] = std::uint8_t(255 * x / (w - 1));
      p[1] = std::uint8_t(255 * y / (h - 1));
      p[2] = std::uint8_t(128 + 64 * std::sin(x * 0.1) * std::cos(y * 0.1));
      p[3] = 255;
    }
  }
  return img;
}

}  // namespace roomcast::test
