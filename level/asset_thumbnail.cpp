#include "level/asset_thumbnail.hpp"

#include <algorithm>
#include <chrono>
#include <system_error>

#include "level/names.hpp"
#include "level/scene_builder.hpp"
#include "renderer/image_io.hpp"
#include "renderer/rasterizer.hpp"

namespace roomcast::level {
namespace {

namespace fs = std::filesystem;

// The renderer's default background, behind a scaled-down image.
constexpr std::uint8_t background[3] = {32, 36, 40};

std::string named(const fs::path& file, const asset_store& assets) {
  return file.lexically_relative(assets.root()).generic_string();
}

double ms_since(std::chrono::steady_clock::time_point t0) {
  return std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
}

result<thumbnail> model_thumbnail(const fs::path& file, asset_store& assets, int size) {
  const auto t0 = std::chrono::steady_clock::now();
  auto opened = open_level(file, assets);
  if (!opened) return error{assets.relative(opened.message())};
  auto built = build_scene(opened->level, opened->level_dir, assets);
  if (!built) return error{named(file, assets) + ": " + assets.relative(built.message())};
  thumbnail out;
  out.load_ms = ms_since(t0);
  const auto t1 = std::chrono::steady_clock::now();
  out.picture = render::image(size, size);
  render::render_context context(1);
  render::render_frame(built->scene, built->spawn, {&out.picture, nullptr}, context);
  out.draw_ms = ms_since(t1);
  std::uint64_t triangles = 0;
  for (const auto& m : built->scene.models)
    if (m.mesh) triangles += m.mesh->triangle_count();
  out.triangles = triangles;
  return out;
}

}  // namespace

result<file_identity> identity_of(const fs::path& file) {
  std::error_code ec;
  const auto bytes = fs::file_size(file, ec);
  if (ec) return error{file.string() + ": " + ec.message()};
  const auto time = fs::last_write_time(file, ec);
  if (ec) return error{file.string() + ": " + ec.message()};
  const auto sys = std::chrono::file_clock::to_sys(time);  // Unix time, so the tag reads as one
  const auto ns = std::chrono::duration_cast<std::chrono::nanoseconds>(sys.time_since_epoch()).count();
  return file_identity{std::uint64_t(bytes), std::int64_t(ns)};
}

render::image fit_image(const render::image& src, int size) {
  render::image out(size, size);
  for (std::size_t i = 0; i < out.pixel_count(); ++i) {
    std::copy(background, background + 3, &out.rgba[i * 4]);
    out.rgba[i * 4 + 3] = 255;
  }
  if (src.width <= 0 || src.height <= 0) return out;
  const double scale = std::min(1.0, double(size) / double(std::max(src.width, src.height)));
  const int w = std::max(1, int(src.width * scale + 0.5)), h = std::max(1, int(src.height * scale + 0.5));
  const int left = (size - w) / 2, top = (size - h) / 2;
  for (int y = 0; y < h; ++y) {
    const int y0 = y * src.height / h, y1 = std::max(y0 + 1, (y + 1) * src.height / h);
    for (int x = 0; x < w; ++x) {
      const int x0 = x * src.width / w, x1 = std::max(x0 + 1, (x + 1) * src.width / w);
      unsigned sum[4] = {0, 0, 0, 0};
      for (int sy = y0; sy < y1; ++sy)
        for (int sx = x0; sx < x1; ++sx)
          for (int c = 0; c < 4; ++c) sum[c] += src.pixel(sx, sy)[c];
      const unsigned n = unsigned((y1 - y0) * (x1 - x0));
      std::uint8_t* p = out.pixel(left + x, top + y);
      // Transparent parts of a sprite image show the background through.
      const unsigned a = sum[3] / n;
      for (int c = 0; c < 3; ++c) p[c] = std::uint8_t((sum[c] / n * a + background[c] * (255 - a)) / 255);
    }
  }
  return out;
}

result<thumbnail> make_thumbnail(const fs::path& file, asset_store& assets, int size) {
  const asset_kind kind = asset_kind_of(file.filename().string());
  if (kind == asset_kind::model) return model_thumbnail(file, assets, size);
  if (kind != asset_kind::texture)
    return error{named(file, assets) +
                 ": only models (.obj, .glb, .gltf) and images (.png, .jpg, .jpeg) have thumbnails"};
  // Read afresh, not through the store: a thumbnail is made once per file anyway.
  const auto t0 = std::chrono::steady_clock::now();
  auto image = render::read_image(file);
  if (!image) return error{assets.relative(image.message())};
  thumbnail out;
  out.load_ms = ms_since(t0);
  const auto t1 = std::chrono::steady_clock::now();
  out.picture = fit_image(*image, size);
  out.draw_ms = ms_since(t1);
  return out;
}

}  // namespace roomcast::level
