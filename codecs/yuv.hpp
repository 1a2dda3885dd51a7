#pragma once

#include <cstddef>
#include <cstdint>
#include <vector>

#include "renderer/image.hpp"

namespace roomcast::render {

// A picture in I420 (planar 4:2:0, BT.601 limited range as libyuv converts):
// what the encoders take and the decoders give. Even width and height.
struct yuv_picture {
  int width = 0;
  int height = 0;
  std::vector<std::uint8_t> data;  // Y, then U, then V, each plane packed

  void resize(int w, int h);
  std::uint8_t* y() { return data.data(); }
  std::uint8_t* u() { return y() + std::size_t(width) * std::size_t(height); }
  std::uint8_t* v() { return u() + std::size_t(width / 2) * std::size_t(height / 2); }
  const std::uint8_t* y() const { return data.data(); }
  const std::uint8_t* u() const { return y() + std::size_t(width) * std::size_t(height); }
  const std::uint8_t* v() const { return u() + std::size_t(width / 2) * std::size_t(height / 2); }
};

// RGBA to I420 and back (libyuv); the image's width and height must be even.
void rgba_to_yuv(const image& rgba, yuv_picture& out);
void yuv_to_rgba(const yuv_picture& yuv, image& out);
// libyuv's SSIM (0..1) and PSNR (dB) over all three planes; sizes must match.
double yuv_ssim(const yuv_picture& a, const yuv_picture& b);
double yuv_psnr(const yuv_picture& a, const yuv_picture& b);

}  // namespace roomcast::render
