#pragma once

#include <cstdint>
#include <filesystem>
#include <optional>
#include <string>

#include "common/result.hpp"
#include "level/asset_store.hpp"
#include "renderer/image.hpp"

namespace roomcast::level {

// The small pictures of the asset browser (docs/http-api.md "GET
// /api/assets/thumbnail"): a model drawn by the renderer as its bare-model
// level (docs/rendering.md "A bare OBJ as a level": that camera, those
// lights), an image scaled down to fit. Always size x size, opaque. No
// threads or caching here: the server renders them off its I/O threads and
// keeps them (server/session/thumbnails).
inline constexpr int thumbnail_size = 128;

struct thumbnail {
  render::image picture;                   // thumbnail_size square
  std::optional<std::uint64_t> triangles;  // a model's
  double load_ms = 0, draw_ms = 0;         // reading the file (or the store's copy), drawing or scaling
};

// What a thumbnail is kept against: the file's size and modification time.
// A replace (a rename over the file) changes the time, and in practice the size.
struct file_identity {
  std::uint64_t bytes = 0;
  std::int64_t mtime_ns = 0;
  bool operator==(const file_identity&) const = default;
};
result<file_identity> identity_of(const std::filesystem::path& file);

// `file` must already be resolved under the store's root and be a model
// (.obj, .glb, .gltf) or an image (.png, .jpg, .jpeg); anything else, or a
// file that does not load, is an error naming the file relative to the root.
result<thumbnail> make_thumbnail(const std::filesystem::path& file, asset_store& assets,
                                 int size = thumbnail_size);

// `src` scaled to fit a size x size square (its aspect kept, centred on the
// thumbnail background), each pixel the mean of the source pixels it covers.
render::image fit_image(const render::image& src, int size);

}  // namespace roomcast::level
