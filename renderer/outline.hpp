#pragma once

#include <cstdint>
#include <span>
#include <vector>

#include "renderer/image.hpp"

namespace roomcast::render {

// An object to mark in a finished frame: every pixel whose id (the frame's id
// buffer, see frame_target) is `id` is tinted toward `color`, and its rim gets
// a solid line of `color`, so a selection shows whatever its own colours are.
struct outline_mark {
  std::uint32_t id = 0;
  std::uint8_t r = 255, g = 160, b = 0;
};

// How thick the rim is, in pixels, and how strongly the inside is tinted
// (0..256, out of 256).
inline constexpr int outline_width = 2;
inline constexpr int outline_tint = 56;

// Marks `marks` in `frame` from its id buffer `ids` (one id per pixel, as
// render_frame writes it). A pixel is on the rim when a pixel within
// outline_width of it (along a row or a column) shows another id; the
// frame's border is not a rim (the object goes on beyond it). Where several marks share an id the first wins.
// Ids of 0 (the background) are never marked. Does nothing when `ids` does not match the frame's size.
void draw_outlines(image& frame, std::span<const std::uint32_t> ids, std::span<const outline_mark> marks);

}  // namespace roomcast::render
