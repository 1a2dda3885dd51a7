// Micro-benchmarks of the renderer's hot stages (Google Benchmark):
// whole frames of the shared bunny and the default level, with the time of
// each stage as counters, one tile's rasterization, and frame encoding.
//
//   build/release/bench/roomcast-bench-stages [--benchmark_filter=Frame]

#include <benchmark/benchmark.h>

#include <filesystem>
#include <map>
#include <random>
#include <stdexcept>

#include "renderer/image_io.hpp"
#include "renderer/rasterizer.hpp"
#include "renderer/tile_raster.hpp"
#include "server/scene_builder.hpp"

namespace {

namespace fs = std::filesystem;
using namespace roomcast;

struct loaded {
  render::scene scene;
  render::camera camera;
};

// A level (or OBJ) loaded once per process, as the render tool loads it.
const loaded& level(const fs::path& file) {
  static std::map<fs::path, loaded> cache;
  if (auto it = cache.find(file); it != cache.end()) return it->second;
  server::asset_store assets(file.parent_path());
  auto opened = server::open_level(file, assets);
  if (!opened) throw std::runtime_error(opened.message());
  auto built = server::build_scene(opened->level, opened->level_dir, assets);
  if (!built) throw std::runtime_error(built.message());
  built->scene.sprites.clear();
  return cache.emplace(file, loaded{std::move(built->scene), built->spawn}).first->second;
}

void frame(benchmark::State& state, const fs::path& file) {
  const loaded& l = level(file);
  render::render_context ctx(int(state.range(0)));
  render::image img(1280, 720);
  double vertex = 0, setup = 0, raster = 0;
  for (auto _ : state) {
    const render::frame_stats st = render::render_frame(l.scene, l.camera, {&img, nullptr}, ctx);
    vertex += st.vertex_ms;
    setup += st.setup_ms;
    raster += st.raster_ms;
  }
  const double n = double(state.iterations());
  state.counters["vertex_ms"] = vertex / n;
  state.counters["setup_ms"] = setup / n;
  state.counters["raster_ms"] = raster / n;
}

const fs::path source = ROOMCAST_SOURCE_DIR;
const fs::path shared = ROOMCAST_SHARED_DIR;

void BM_FrameBunny(benchmark::State& s) {
  frame(s, shared / "models/stanford-bunny.obj");
}
void BM_FrameDefaultLevel(benchmark::State& s) {
  frame(s, source / "levels/default.json");
}
BENCHMARK(BM_FrameBunny)->Arg(1)->Arg(2)->Unit(benchmark::kMillisecond)->UseRealTime();
BENCHMARK(BM_FrameDefaultLevel)->Arg(1)->Arg(2)->Unit(benchmark::kMillisecond)->UseRealTime();

// One 64x64 tile, many small triangles (the bunny's kind: a few pixels each)
// or a few large ones that cover it.
void tile(benchmark::State& state, int triangle_pixels, int count) {
  using namespace render::detail;
  std::vector<std::uint32_t> color(64 * 64);
  std::vector<float> depth(64 * 64);
  frame_buffers fb;
  fb.width = fb.height = fb.stride = fb.padded_height = 64;
  fb.color = color.data();
  fb.depth = depth.data();
  std::mt19937 rng(1);
  std::uniform_real_distribution<float> pos(0, 64.0f * subpixel_one),
      jitter(0, float(triangle_pixels) * subpixel_one);
  std::vector<shaded_triangle> tris(static_cast<std::size_t>(count));
  for (auto& t : tris) {
    const float x = pos(rng), y = pos(rng);
    t.x[0] = std::int32_t(x);
    t.y[0] = std::int32_t(y);
    t.x[1] = std::int32_t(x + jitter(rng));
    t.y[1] = std::int32_t(y);
    t.x[2] = std::int32_t(x);
    t.y[2] = std::int32_t(y + jitter(rng));
    for (int k = 0; k < 3; ++k) {
      t.inv_w[k] = 0.5f + 0.1f * float(k);
      t.r[k] = t.g[k] = t.b[k] = 0.5f;
    }
    t.id = 1;
  }
  for (auto _ : state) {
    clear_tile(fb, {0, 0, 64, 64}, 0, 0.0f);
    for (const auto& t : tris) raster_shaded(fb, {0, 0, 64, 64}, t);
    benchmark::DoNotOptimize(color.data());
  }
  state.counters["triangles/s"] =
      benchmark::Counter(double(count) * double(state.iterations()), benchmark::Counter::kIsRate);
}
void BM_TileSmallTriangles(benchmark::State& s) {
  tile(s, 4, 512);
}
void BM_TileLargeTriangles(benchmark::State& s) {
  tile(s, 64, 16);
}
BENCHMARK(BM_TileSmallTriangles);
BENCHMARK(BM_TileLargeTriangles);

render::image test_frame() {
  const loaded& l = level(source / "levels/default.json");
  render::render_context ctx(2);
  render::image img(1280, 720);
  render::render_frame(l.scene, l.camera, {&img, nullptr}, ctx);
  return img;
}

void BM_EncodeJpeg(benchmark::State& state) {
  const render::image img = test_frame();
  render::jpeg_encoder enc;
  std::vector<std::uint8_t> out;
  for (auto _ : state) {
    auto r = enc.encode(img, int(state.range(0)), out);
    benchmark::DoNotOptimize(out.data());
  }
  state.counters["bytes"] = double(out.size());
}
BENCHMARK(BM_EncodeJpeg)->Arg(75)->Unit(benchmark::kMillisecond);

void BM_EncodePng(benchmark::State& state) {
  const render::image img = test_frame();
  std::size_t size = 0;
  for (auto _ : state) {
    auto r = render::encode_png(img, 1);
    size = r ? r->size() : 0;
  }
  state.counters["bytes"] = double(size);
}
BENCHMARK(BM_EncodePng)->Unit(benchmark::kMillisecond);

}  // namespace

BENCHMARK_MAIN();
