#include "renderer/texture.hpp"

#include <algorithm>

namespace roomcast::render {
namespace {

std::uint32_t* row_of(texture& tex, const texture::level& l, int y) {
  return tex.texels.data() + l.offset + std::size_t(y) * std::size_t(l.stride());
}

// Room for a level of that size after the texels so far.
texture::level append_level(texture& tex, int width, int height) {
  texture::level l;
  l.width = width;
  l.height = height;
  l.offset = std::int32_t(tex.texels.size());
  tex.texels.resize(tex.texels.size() + std::size_t(l.stride()) * std::size_t(height));
  return l;
}

// Each row's copy of its first texel, after its last (see texture::level).
void repeat_first_column(texture& tex, const texture::level& l) {
  for (int y = 0; y < l.height; ++y) {
    std::uint32_t* row = row_of(tex, l, y);
    row[l.width] = row[0];
  }
}

// Appends the level after `in` to the texels: each texel the rounded mean of
// a 2x2 block of the one before. An odd size drops its last row or column,
// as the sizes round down; a size of 1 averages the one texel with itself.
texture::level halve(texture& tex, const texture::level in) {
  const texture::level out = append_level(tex, std::max(1, in.width / 2), std::max(1, in.height / 2));
  const int dx = in.width > 1 ? 1 : 0, dy = in.height > 1 ? 1 : 0;
  for (int y = 0; y < out.height; ++y) {
    const std::uint32_t* row0 = row_of(tex, in, 2 * y);
    const std::uint32_t* row1 = row0 + std::size_t(dy) * std::size_t(in.stride());
    std::uint32_t* dst = row_of(tex, out, y);
    for (int x = 0; x < out.width; ++x) {
      const std::uint32_t a = row0[2 * x], b = row0[2 * x + dx], c = row1[2 * x], d = row1[2 * x + dx];
      std::uint32_t texel = 0xff000000u;
      for (int shift = 0; shift < 24; shift += 8) {
        const std::uint32_t sum =
            ((a >> shift) & 0xff) + ((b >> shift) & 0xff) + ((c >> shift) & 0xff) + ((d >> shift) & 0xff);
        texel |= ((sum + 2) / 4) << shift;
      }
      dst[x] = texel;
    }
  }
  repeat_first_column(tex, out);
  return out;
}

}  // namespace

std::size_t texture::bytes() const {
  return texels.size() * sizeof(std::uint32_t);
}

texture make_texture(const image& img) {
  texture tex;
  // The whole chain is less than 4/3 of the image, with its repeated columns.
  const std::size_t first = std::size_t(img.width + 1) * std::size_t(img.height);
  tex.texels.reserve(first + first / 3 + 64);
  const texture::level base = append_level(tex, img.width, img.height);
  // The image's rows are top first; texture rows bottom first (v = 0 is the bottom).
  for (int y = 0; y < img.height; ++y) {
    std::uint32_t* row = row_of(tex, base, img.height - 1 - y);
    for (int x = 0; x < img.width; ++x) {
      const std::uint8_t* p = img.pixel(x, y);
      row[x] = std::uint32_t(p[0]) | std::uint32_t(p[1]) << 8 | std::uint32_t(p[2]) << 16 | 0xff000000u;
    }
  }
  repeat_first_column(tex, base);
  tex.levels.push_back(base);
  while (tex.levels.back().width > 1 || tex.levels.back().height > 1)
    tex.levels.push_back(halve(tex, tex.levels.back()));
  return tex;
}

}  // namespace roomcast::render
