#pragma once

#include <cstddef>
#include <cstdint>
#include <vector>

namespace roomcast::render {

// An 8-bit RGBA image, top row first, 4 bytes a pixel (R, G, B, A): frames,
// sprite textures and golden images all use it.
struct image {
  int width = 0;
  int height = 0;
  std::vector<std::uint8_t> rgba;

  image() = default;
  image(int w, int h) : width(w), height(h), rgba(std::size_t(w) * std::size_t(h) * 4, 0) {}

  std::size_t pixel_count() const { return std::size_t(width) * std::size_t(height); }
  std::uint8_t* pixel(int x, int y) {
    return &rgba[(std::size_t(y) * std::size_t(width) + std::size_t(x)) * 4];
  }
  const std::uint8_t* pixel(int x, int y) const {
    return &rgba[(std::size_t(y) * std::size_t(width) + std::size_t(x)) * 4];
  }
  // Resizes without keeping the contents; keeps the allocation when it can.
  void resize(int w, int h) {
    width = w;
    height = h;
    rgba.resize(std::size_t(w) * std::size_t(h) * 4);
  }
};

}  // namespace roomcast::render
