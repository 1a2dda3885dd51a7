#include "renderer/outline.hpp"

#include <cstddef>

namespace roomcast::render {

namespace {

const outline_mark* find_mark(std::span<const outline_mark> marks, std::uint32_t id) {
  for (const outline_mark& m : marks)
    if (m.id == id) return &m;
  return nullptr;
}

std::uint8_t mix(std::uint8_t from, std::uint8_t to, int weight) {
  return std::uint8_t((int(from) * (256 - weight) + int(to) * weight + 128) >> 8);
}

}  // namespace

void draw_outlines(image& frame, std::span<const std::uint32_t> ids, std::span<const outline_mark> marks) {
  const int w = frame.width, h = frame.height;
  if (marks.empty() || ids.size() != frame.pixel_count() || w <= 0 || h <= 0) return;
  const auto id_at = [&](int x, int y) { return ids[std::size_t(y) * std::size_t(w) + std::size_t(x)]; };
  for (int y = 0; y < h; ++y) {
    for (int x = 0; x < w; ++x) {
      const std::uint32_t id = id_at(x, y);
      if (id == 0) continue;
      const outline_mark* m = find_mark(marks, id);
      if (!m) continue;
      bool rim = false;
      for (int d = 1; d <= outline_width && !rim; ++d)
        rim = (x >= d && id_at(x - d, y) != id) || (x + d < w && id_at(x + d, y) != id) ||
              (y >= d && id_at(x, y - d) != id) || (y + d < h && id_at(x, y + d) != id);
      std::uint8_t* p = frame.pixel(x, y);
      if (rim) {
        p[0] = m->r;
        p[1] = m->g;
        p[2] = m->b;
      } else {
        p[0] = mix(p[0], m->r, outline_tint);
        p[1] = mix(p[1], m->g, outline_tint);
        p[2] = mix(p[2], m->b, outline_tint);
      }
    }
  }
}

}  // namespace roomcast::render
