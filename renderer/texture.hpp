#pragma once

#include <cstddef>
#include <cstdint>
#include <vector>

#include "renderer/image.hpp"

namespace roomcast::render {

// A model texture (docs/rendering.md "Textures on models") as the rasterizer
// samples it: the image and its mip chain, made once when the asset is loaded
// and shared, immutable, by every model and frame that uses it.
struct texture {
  // One level: width x height texels from `offset` in `texels`, bottom row
  // first, so that row t is texture coordinate v = (t + 0.5) / height.
  struct level {
    int width = 0, height = 0;
    std::int32_t offset = 0;
  };
  // levels[0] is the image; each next one halves it (2x2 box average, sizes
  // rounded down, at least 1) down to 1x1.
  std::vector<level> levels;
  // Every level's texels, one after the other, packed (R in the low byte,
  // alpha 255): one array, so that a gather with one base address reaches
  // any level.
  std::vector<std::uint32_t> texels;

  const std::uint32_t* texels_of(std::size_t l) const { return texels.data() + levels[l].offset; }
  // The rules wrap both coordinates (repeat). Clamping to the edge exists
  // only so that tests can show the golden thresholds catch a renderer that
  // clamps; nothing else sets it.
  enum class wrap_mode { repeat, clamp_to_edge };
  wrap_mode wrap = wrap_mode::repeat;

  int width() const { return levels.empty() ? 0 : levels[0].width; }
  int height() const { return levels.empty() ? 0 : levels[0].height; }
  // What the texture holds in memory, every level counted.
  std::size_t bytes() const;
};

// The texture of an image (its alpha ignored), with its whole mip chain.
// `img` must have a size of at least 1x1 and at most 2^30 pixels.
texture make_texture(const image& img);

}  // namespace roomcast::render
