#include "renderer/texture.hpp"

#include <algorithm>

namespace roomcast::render {
namespace {

// Appends the level after `in` to the texels: each texel the rounded mean of
// a 2x2 block of the one before. An odd size drops its last row or column,
// as the sizes round down; a size of 1 averages the one texel with itself.
texture::level halve(texture& tex, const texture::level in) {
  texture::level out;
  out.width = std::max(1, in.width / 2);
  out.height = std::max(1, in.height / 2);
  out.offset = std::int32_t(tex.texels.size());
  tex.texels.resize(tex.texels.size() + std::size_t(out.width) * std::size_t(out.height));
  const std::uint32_t* src = tex.texels.data() + in.offset;
  std::uint32_t* dst = tex.texels.data() + out.offset;
  const int dx = in.width > 1 ? 1 : 0, dy = in.height > 1 ? 1 : 0;
  for (int y = 0; y < out.height; ++y) {
    const std::uint32_t* row0 = src + std::size_t(2 * y) * std::size_t(in.width);
    const std::uint32_t* row1 = row0 + std::size_t(dy) * std::size_t(in.width);
    for (int x = 0; x < out.width; ++x) {
      const std::uint32_t a = row0[2 * x], b = row0[2 * x + dx], c = row1[2 * x], d = row1[2 * x + dx];
      std::uint32_t texel = 0xff000000u;
      for (int shift = 0; shift < 24; shift += 8) {
        const std::uint32_t sum =
            ((a >> shift) & 0xff) + ((b >> shift) & 0xff) + ((c >> shift) & 0xff) + ((d >> shift) & 0xff);
        texel |= ((sum + 2) / 4) << shift;
      }
      dst[std::size_t(y) * std::size_t(out.width) + std::size_t(x)] = texel;
    }
  }
  return out;
}

}  // namespace

std::size_t texture::bytes() const {
  return texels.size() * sizeof(std::uint32_t);
}

texture make_texture(const image& img) {
  texture tex;
  // The whole chain is less than 4/3 of the image.
  tex.texels.reserve(img.pixel_count() + img.pixel_count() / 3 + 64);
  tex.texels.resize(img.pixel_count());
  // The image's rows are top first; texture rows bottom first (v = 0 is the bottom).
  for (int y = 0; y < img.height; ++y) {
    std::uint32_t* row = tex.texels.data() + std::size_t(img.height - 1 - y) * std::size_t(img.width);
    for (int x = 0; x < img.width; ++x) {
      const std::uint8_t* p = img.pixel(x, y);
      row[x] = std::uint32_t(p[0]) | std::uint32_t(p[1]) << 8 | std::uint32_t(p[2]) << 16 | 0xff000000u;
    }
  }
  tex.levels.push_back({img.width, img.height, 0});
  while (tex.levels.back().width > 1 || tex.levels.back().height > 1)
    tex.levels.push_back(halve(tex, tex.levels.back()));
  return tex;
}

}  // namespace roomcast::render
