// Micro-benchmarks of the renderer's hot stages (Google Benchmark):
// whole frames of the Stanford bunny and the default level, with the time of
// each stage (vertex, setup and binning, tiles) and the heap allocations per
// frame as counters; the vertex stage alone; one tile's rasterization; frame
// encoding; and render + JPEG encode as the server does it.
//
//   build/release/bench/roomcast-bench-stages [--benchmark_filter=Frame]
//   build/release/bench/roomcast-bench-stages --benchmark_filter=FrameWithHandles --benchmark_repetitions=5

#include <benchmark/benchmark.h>

#include <atomic>
#include <cerrno>
#include <cstdint>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <map>
#include <random>
#include <stdexcept>

#include <turbojpeg.h>
#include <glm/geometric.hpp>
#include <glm/gtc/type_ptr.hpp>

#include "codecs/image_encoders.hpp"
#include "level/scene_builder.hpp"
#include "renderer/handles.hpp"
#include "renderer/lighting.hpp"
#include "renderer/outline.hpp"
#include "renderer/rasterizer.hpp"
#include "renderer/tile_raster.hpp"
#include "renderer/transform.hpp"
#include "renderer/vertex_stage.hpp"

// Every heap allocation of the process (the renderer, oneTBB, TurboJPEG...)
// is counted, so a benchmark can report allocations per frame: glibc's
// allocator functions are wrapped by definitions in the executable.
namespace {
std::atomic<std::uint64_t> allocations{0};
inline void count_allocation() {
  allocations.fetch_add(1, std::memory_order_relaxed);
}
}  // namespace

// Not under AddressSanitizer, whose allocator must see every allocation.
#if defined(__GLIBC__) && !defined(__SANITIZE_ADDRESS__)
extern "C" {
void* __libc_malloc(std::size_t);
void* __libc_calloc(std::size_t, std::size_t);
void* __libc_realloc(void*, std::size_t);
void* __libc_memalign(std::size_t, std::size_t);

void* malloc(std::size_t n) noexcept {
  count_allocation();
  return __libc_malloc(n);
}
void* calloc(std::size_t n, std::size_t size) noexcept {
  count_allocation();
  return __libc_calloc(n, size);
}
void* realloc(void* p, std::size_t n) noexcept {
  count_allocation();
  return __libc_realloc(p, n);
}
void* memalign(std::size_t alignment, std::size_t n) noexcept {
  count_allocation();
  return __libc_memalign(alignment, n);
}
void* aligned_alloc(std::size_t alignment, std::size_t n) noexcept {
  count_allocation();
  return __libc_memalign(alignment, n);
}
int posix_memalign(void** p, std::size_t alignment, std::size_t n) noexcept {
  count_allocation();
  *p = __libc_memalign(alignment, n);
  return *p ? 0 : ENOMEM;
}
}
#endif

namespace {

namespace fs = std::filesystem;
using namespace roomcast;

// The render tool's switch: ROOMCAST_COARSE_DEPTH=0 times frames without the
// coarse depth test.
render::render_options bench_render_options() {
  const char* v = std::getenv("ROOMCAST_COARSE_DEPTH");
  render::render_options options;
  options.coarse_depth = !(v && std::strcmp(v, "0") == 0);
  return options;
}

struct loaded {
  render::scene scene;
  render::camera camera;
};

// A level (or OBJ) loaded once per process, as the render tool loads it.
const loaded& level(const fs::path& file) {
  static std::map<fs::path, loaded> cache;
  if (auto it = cache.find(file); it != cache.end()) return it->second;
  level::asset_store assets(file.parent_path());
  auto opened = level::open_level(file, assets);
  if (!opened) throw std::runtime_error(opened.message());
  auto built = level::build_scene(opened->level, opened->level_dir, assets);
  if (!built) throw std::runtime_error(built.message());
  built->scene.sprites.clear();
  return cache.emplace(file, loaded{std::move(built->scene), built->spawn}).first->second;
}

void frame(benchmark::State& state, const fs::path& file) {
  const loaded& l = level(file);
  render::render_context ctx(int(state.range(0)), bench_render_options());
  render::image img(1280, 720);
  double vertex = 0, setup = 0, raster = 0;
  // Warm up: the context's buffers grow to the frame's size once.
  render::render_frame(l.scene, l.camera, {&img, nullptr}, ctx);
  const std::uint64_t allocations_before = allocations.load();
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
  state.counters["allocs/frame"] = double(allocations.load() - allocations_before) / n;
}

const fs::path source = ROOMCAST_SOURCE_DIR;
const fs::path models = source / "tests/models";

void BM_FrameBunny(benchmark::State& s) {
  frame(s, models / "stanford-bunny.obj");
}
void BM_FrameDefaultLevel(benchmark::State& s) {
  frame(s, source / "levels/default.json");
}
BENCHMARK(BM_FrameBunny)->Arg(1)->Arg(2)->Unit(benchmark::kMillisecond)->UseRealTime();
BENCHMARK(BM_FrameDefaultLevel)->Arg(1)->Arg(2)->Unit(benchmark::kMillisecond)->UseRealTime();

// The vertex stage alone, on one thread: the bunny's 34,834 vertices
// transformed, lit by the bare-OBJ level's sun and one point light, snapped.
void BM_VertexStage(benchmark::State& state) {
  const loaded& l = level(models / "stanford-bunny.obj");
  const render::model_instance& m = l.scene.models.front();
  const render::mesh& mesh = *m.mesh;
  std::vector<float> soa;
  render::light_rig rig;
  rig.ambient = glm::vec3(l.scene.ambient);
  if (l.scene.sun) {
    rig.has_sun = true;
    rig.sun_toward = -glm::normalize(l.scene.sun->direction);
    rig.sun_radiance = l.scene.sun->color * l.scene.sun->power;
  }
  const std::size_t lights = l.scene.lights.size();
  soa.resize(lights * 6);
  for (std::size_t i = 0; i < lights; ++i) {
    const auto& p = l.scene.lights[i];
    const float v[6] = {p.position.x,        p.position.y,        p.position.z,
                        p.color.r * p.power, p.color.g * p.power, p.color.b * p.power};
    for (int k = 0; k < 6; ++k) soa[std::size_t(k) * lights + i] = v[k];
  }
  rig.point_count = int(lights);
  rig.px = soa.data();
  rig.py = rig.px + lights;
  rig.pz = rig.py + lights;
  rig.pr = rig.pz + lights;
  rig.pg = rig.pr + lights;
  rig.pb = rig.pg + lights;

  const glm::dmat4 world = render::model_matrix(m);
  const glm::dmat4 vp =
      render::projection_matrix(l.scene.fov, 1280.0 / 720.0) * render::view_matrix(l.camera);
  const glm::mat4 mvp(vp * world), world_f(world);
  const glm::mat3 normal(render::normal_matrix(world));
  std::vector<render::detail::vertex_hot> hot(mesh.vertex_count());
  std::vector<render::detail::vertex_cold> cold(mesh.vertex_count());
  render::detail::vertex_job job;
  job.positions = mesh.positions.data();
  job.normals = mesh.normals.data();
  std::memcpy(job.mvp, glm::value_ptr(mvp), sizeof job.mvp);
  std::memcpy(job.world, glm::value_ptr(world_f), sizeof job.world);
  std::memcpy(job.normal, glm::value_ptr(normal), sizeof job.normal);
  job.rig = &rig;
  job.bounds = {float(render::near_plane), float(render::far_plane), 8192.0f / 640.0f, 8192.0f / 360.0f};
  job.snap_x = 640.0f * render::detail::subpixel_one;
  job.snap_y = 360.0f * render::detail::subpixel_one;
  job.hot = hot.data();
  job.cold = cold.data();
  for (auto _ : state) {
    render::detail::transform_vertices(job, 0, mesh.vertex_count());
    benchmark::DoNotOptimize(hot.data());
  }
  state.counters["vertices/s"] = benchmark::Counter(double(mesh.vertex_count()) * double(state.iterations()),
                                                    benchmark::Counter::kIsRate);
}
BENCHMARK(BM_VertexStage)->Unit(benchmark::kMicrosecond);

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

// The server's encoder on a 1280x720 frame of the default level.
void BM_EncodeJpeg(benchmark::State& state) {
  const render::image img = test_frame();
  render::jpeg_encoder enc;
  std::vector<std::uint8_t> out;
  auto r = enc.encode(img, int(state.range(0)), out);
  const std::uint64_t allocations_before = allocations.load();
  for (auto _ : state) {
    r = enc.encode(img, int(state.range(0)), out);
    benchmark::DoNotOptimize(out.data());
  }
  state.counters["bytes"] = double(out.size());
  state.counters["allocs/frame"] =
      double(allocations.load() - allocations_before) / double(state.iterations());
}
BENCHMARK(BM_EncodeJpeg)->Arg(75)->Unit(benchmark::kMillisecond);

// TurboJPEG's options on the same frame, for the choice the encoder makes
// (fast DCT, 4:2:0, straight from RGBA): range(0) is TJFLAG_FASTDCT or 0,
// range(1) the subsampling (TJSAMP_420, TJSAMP_422, TJSAMP_444).
void BM_EncodeJpegOptions(benchmark::State& state) {
  const render::image img = test_frame();
  tjhandle h = tjInitCompress();
  const int subsamp = int(state.range(1));
  std::vector<unsigned char> buffer(tjBufSize(img.width, img.height, subsamp));
  unsigned long size = 0;
  for (auto _ : state) {
    unsigned char* out = buffer.data();
    size = static_cast<unsigned long>(buffer.size());
    if (tjCompress2(h, img.rgba.data(), img.width, img.width * 4, img.height, TJPF_RGBA, &out, &size, subsamp,
                    75, int(state.range(0)) | TJFLAG_NOREALLOC) != 0)
      state.SkipWithError(tjGetErrorStr2(h));
    benchmark::DoNotOptimize(out);
  }
  tjDestroy(h);
  state.counters["bytes"] = double(size);
}
BENCHMARK(BM_EncodeJpegOptions)
    ->ArgNames({"fastdct", "subsamp"})
    ->Args({TJFLAG_FASTDCT, TJSAMP_420})
    ->Args({0, TJSAMP_420})
    ->Args({TJFLAG_FASTDCT, TJSAMP_422})
    ->Args({TJFLAG_FASTDCT, TJSAMP_444})
    ->Unit(benchmark::kMillisecond);

// The model nearest the middle of the view, as a selection to draw handles at.
std::size_t middle_model(const loaded& l) {
  const glm::dvec3 eye(l.camera.position), forward = render::camera_forward(l.camera);
  std::size_t best = 0;
  double best_off = 1e300;
  for (std::size_t i = 0; i < l.scene.models.size(); ++i) {
    const glm::dvec3 d = glm::dvec3(l.scene.models[i].position) - eye;
    const double depth = glm::dot(d, forward);
    if (depth < 1.0) continue;
    const double off = glm::length(d - forward * depth) / depth;
    if (off < best_off) best_off = off, best = i;
  }
  return best;
}

struct handles_frame {
  render::outline_mark outline;
  render::handle_set handles;
  std::vector<render::light_marker> lights;
};

handles_frame handles_for(const loaded& l, render::handle_kind kind) {
  const std::size_t m = middle_model(l);
  handles_frame f{{std::uint32_t(m + 1), 255, 160, 0}, {}, {}};
  if (kind == render::handle_kind::none) return f;
  f.handles.kind = kind;
  f.handles.centre = glm::dvec3(l.scene.models[m].position);
  f.handles.axes = render::handle_axes(kind, glm::dvec3(l.scene.models[m].rotation));
  for (std::size_t i = 0; i < l.scene.lights.size(); ++i)
    f.lights.push_back(
        {glm::dvec3(l.scene.lights[i].position), 255, 240, 200, render::light_id_bit | std::uint32_t(i + 1)});
  return f;
}

void draw_overlay(const loaded& l, const handles_frame& f, render::image& img,
                  std::vector<std::uint32_t>& ids) {
  render::draw_light_markers(img, ids, l.camera, l.scene.fov, f.lights);
  render::draw_outlines(img, ids, {&f.outline, 1});
  render::draw_handles(img, ids, l.camera, l.scene.fov, f.handles);
}

// A client's frame of the default level at 1280x720 with a selection: the id
// buffer, the outline and, for range(0) > 0, the light markers and the
// handles of that kind (1 translate, 2 rotate, 3 scale), as the render pool
// draws them. range(0) 0 is the same frame without handles or markers.
void BM_FrameWithHandles(benchmark::State& state) {
  const loaded& l = level(source / "levels/default.json");
  render::render_context ctx(1, bench_render_options());
  render::image img(1280, 720);
  std::vector<std::uint32_t> ids;
  const handles_frame f = handles_for(l, render::handle_kind(state.range(0)));
  for (auto _ : state) {
    render::render_frame(l.scene, l.camera, {&img, &ids}, ctx);
    draw_overlay(l, f, img, ids);
    benchmark::DoNotOptimize(img.rgba.data());
  }
}
BENCHMARK(BM_FrameWithHandles)->DenseRange(0, 3)->Unit(benchmark::kMillisecond)->UseRealTime();

// The markers and handles alone, over a frame rendered once: what they add
// to a frame, measurable on a busy machine where whole frames vary by more.
void BM_HandlesOverlay(benchmark::State& state) {
  const loaded& l = level(source / "levels/default.json");
  render::render_context ctx(1, bench_render_options());
  render::image img(1280, 720);
  std::vector<std::uint32_t> ids;
  render::render_frame(l.scene, l.camera, {&img, &ids}, ctx);
  // Not the outline: every frame with a selection has it, handles or not.
  const handles_frame f = handles_for(l, render::handle_kind(state.range(0)));
  for (auto _ : state) {
    render::draw_light_markers(img, ids, l.camera, l.scene.fov, f.lights);
    render::draw_handles(img, ids, l.camera, l.scene.fov, f.handles);
    benchmark::DoNotOptimize(img.rgba.data());
  }
}
BENCHMARK(BM_HandlesOverlay)->DenseRange(1, 3)->Unit(benchmark::kMicrosecond);

// What the server does per frame: render the default level at 1280x720, then
// encode it (JPEG q75) on the same thread.
void BM_RenderAndEncodeDefaultLevel(benchmark::State& state) {
  const loaded& l = level(source / "levels/default.json");
  render::render_context ctx(int(state.range(0)), bench_render_options());
  render::image img(1280, 720);
  render::jpeg_encoder enc;
  std::vector<std::uint8_t> out;
  for (auto _ : state) {
    render::render_frame(l.scene, l.camera, {&img, nullptr}, ctx);
    auto r = enc.encode(img, 75, out);
    benchmark::DoNotOptimize(out.data());
  }
}
BENCHMARK(BM_RenderAndEncodeDefaultLevel)->Arg(1)->Arg(2)->Unit(benchmark::kMillisecond)->UseRealTime();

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
