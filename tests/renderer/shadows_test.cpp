// Shadows (docs/rendering.md "Shadows", docs/renderer.md "Shadows"): what is
// in shadow, what casts and receives, and that a scene's maps are kept while
// nothing they depend on changes. The images themselves are held to glref's
// by the golden views of tests/golden/views.txt.
#include "renderer/shadow_maps.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <chrono>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <memory>
#include <string>
#include <thread>

#include "level/level_files.hpp"
#include "level/scene_builder.hpp"
#include "renderer/obj_loader.hpp"
#include "renderer/rasterizer.hpp"
#include "renderer/tile_raster.hpp"
#include "renderer/transform.hpp"
#include "tests/test_support.hpp"

namespace roomcast::render {
namespace {

// A 10 m floor at y = 0 and a 1 m cube standing on it at the origin, lit by
// one light 1 m above the cube: the cube's shadow is the floor between 0.5 m
// and 1 m from its centre along each axis; the floor 3 m away is lit.
// The floor as a grid of 0.25 m cells: lighting is per vertex, and a floor
// of four corners would be lit by their distant light alone.
std::string floor_obj() {
  std::string obj;
  constexpr int cells = 40;
  for (int z = 0; z <= cells; ++z)
    for (int x = 0; x <= cells; ++x)
      obj += "v " + std::to_string(-5.0 + 0.25 * x) + " 0 " + std::to_string(-5.0 + 0.25 * z) + "\n";
  obj += "vn 0 1 0\n";
  for (int z = 0; z < cells; ++z)
    for (int x = 0; x < cells; ++x) {
      const int a = z * (cells + 1) + x + 1, b = a + 1, c = a + cells + 2, d = a + cells + 1;
      const auto v = [](int i) { return std::to_string(i) + "//1 "; };
      obj += "f " + v(a) + v(d) + v(c) + v(b) + "\n";
    }
  return obj;
}
constexpr const char* cube_obj =
    "v -0.5 0 -0.5\nv 0.5 0 -0.5\nv 0.5 1 -0.5\nv -0.5 1 -0.5\n"
    "v -0.5 0 0.5\nv 0.5 0 0.5\nv 0.5 1 0.5\nv -0.5 1 0.5\n"
    "f 1 4 3 2\nf 5 6 7 8\nf 1 5 8 4\nf 2 3 7 6\nf 4 8 7 3\nf 1 2 6 5\n";

std::shared_ptr<const mesh> load(const std::string& text, const char* name) {
  auto m = load_obj_from_string(text, name, {});
  EXPECT_TRUE(m.ok()) << m.message();
  return m.ok() ? m->mesh : nullptr;
}

scene floor_and_cube() {
  scene s;
  model_instance floor;
  floor.mesh = load(floor_obj(), "floor.obj");
  floor.pivot = pivot_mode::origin;
  floor.color = glm::vec3(1.0f);
  floor.id = 1;
  model_instance cube = floor;
  cube.mesh = load(cube_obj, "cube.obj");
  cube.position = {0.0f, 0.0f, 0.0f};
  cube.id = 2;
  s.models = {floor, cube};
  s.lights = {point_light{{0.0f, 2.0f, 0.0f}, 4.0f, glm::vec3(1.0f)}};
  s.ambient = 0.1f;
  s.shadows = true;
  return s;
}

// Looking straight down from 8 m over the origin: the floor fills the view,
// the cube's top in the middle.
const camera above{{0.0f, 8.0f, 0.01f}, 0.0f, -89.0f};

image render(const scene& s, const camera& cam = above) {
  render_context ctx(2);
  image out(200, 200);
  render_frame(s, cam, {&out, nullptr}, ctx);
  return out;
}

// The red channel of the pixel showing world point p from `above`.
int red_at(const image& img, const glm::vec3& p) {
  const glm::dvec4 clip = projection_matrix(60.0, 1.0) * view_matrix(clamped(above)) * glm::dvec4(p, 1.0);
  const int x = int((clip.x / clip.w + 1.0) * 0.5 * img.width);
  const int y = int((1.0 - clip.y / clip.w) * 0.5 * img.height);
  return img.pixel(x, y)[0];
}

// On the floor, 0.75 m from the cube's centre: in its shadow.
const glm::vec3 in_shadow{0.75f, 0.0f, 0.0f};
// 3 m away: lit.
const glm::vec3 in_light{3.0f, 0.0f, 0.0f};

TEST(Shadows, TheFloorUnderAnOccluderGetsTheAmbientTermAlone) {
  const image with = render(floor_and_cube());
  scene off = floor_and_cube();
  off.shadows = false;
  const image without = render(off);
  EXPECT_EQ(red_at(with, in_shadow), 26) << "0.1 of 255 in the shadow";
  EXPECT_GT(red_at(without, in_shadow), 200) << "lit without shadows";
  // Far from the cube, the light reaches the floor either way.
  EXPECT_NEAR(red_at(with, in_light), red_at(without, in_light), 1);
}

TEST(Shadows, AModelThatDoesNotCastLeavesNoShadow) {
  scene s = floor_and_cube();
  s.models[1].cast_shadows = false;
  scene off = floor_and_cube();
  off.shadows = false;
  const image with = render(s), without = render(off);
  EXPECT_NEAR(red_at(with, in_shadow), red_at(without, in_shadow), 1);
}

TEST(Shadows, AModelThatDoesNotReceiveIsLitAsWithoutShadows) {
  // Both models marked as not receiving (as avatars are): every pixel is
  // the unshadowed frame's, byte for byte, though the cube still casts.
  scene s = floor_and_cube();
  s.models[0].receive_shadows = false;
  s.models[1].receive_shadows = false;
  scene off = floor_and_cube();
  off.shadows = false;
  const image with = render(s), without = render(off);
  EXPECT_EQ(with.rgba, without.rgba);
}

TEST(Shadows, AFrameWithoutShadowsIsTheSameWhateverTheModelsSay) {
  scene a = floor_and_cube();
  a.shadows = false;
  scene b = a;
  b.models[1].cast_shadows = false;
  b.models[0].receive_shadows = false;
  EXPECT_EQ(render(a).rgba, render(b).rgba);
}

TEST(Shadows, ASceneKeepsItsMapsUntilALightOrACasterMoves) {
  scene s = floor_and_cube();
  render(s);
  const auto first = s.shadow_data->maps;
  ASSERT_NE(first, nullptr);
  // Another camera and a copy of the scene (as a frame with avatars is) reuse them.
  render(s, camera{{3.0f, 1.7f, 3.0f}, 45.0f, -20.0f});
  scene copy = s;
  render(copy);
  EXPECT_EQ(s.shadow_data->maps, first);
  // A light's colour and power are not in the maps; its position is.
  copy.lights[0].power = 3.0f;
  render(copy);
  EXPECT_EQ(s.shadow_data->maps, first);
  copy.lights[0].position.x = 1.0f;
  render(copy);
  EXPECT_NE(s.shadow_data->maps, first);
  const auto second = s.shadow_data->maps;
  copy.models[1].position.z = 2.0f;
  render(copy);
  EXPECT_NE(s.shadow_data->maps, second);
}

TEST(Shadows, MovingTheOccluderMovesTheShadow) {
  scene s = floor_and_cube();
  const image before = render(s);
  s.models[1].position.x = -2.0f;  // the shadow goes with it
  const image after = render(s);
  EXPECT_EQ(red_at(before, in_shadow), 26);
  EXPECT_GT(red_at(after, in_shadow), 200);
  // The light at the origin throws it away from itself: the floor 3.5 m
  // from the light, beyond the cube, is in it now.
  EXPECT_EQ(red_at(after, {-3.5f, 0.0f, 0.0f}), 26);
}

scene default_level() {
  const auto root = test::source_dir() / "levels";
  level::asset_store assets(root);
  auto opened = level::open_level(root / "default.json", assets);
  EXPECT_TRUE(opened.ok()) << opened.message();
  if (!opened.ok()) return {};
  auto built = level::build_scene(opened->level, opened->level_dir, assets);
  EXPECT_TRUE(built.ok()) << built.message();
  return built.ok() ? built->scene : scene{};
}

// A line of snapshots, as a session's edits make them: an edit's frames
// show the shadows last built until its own are built in the background;
// the first frame with them says how long after the edit it came.
TEST(Shadows, AnEditsFramesShowItsShadowsOnceBuiltAndSayWhen) {
#if defined(__SANITIZE_THREAD__)
  GTEST_SKIP() << "under ThreadSanitizer frames run on one thread and build their own maps (rasterizer.cpp)";
#endif
  scene before = floor_and_cube();
  before.shadow_data->lineage = std::make_shared<shadow_lineage>();
  render_context ctx(2);
  image out(200, 200);
  frame_stats first = render_frame(before, above, {&out, nullptr}, ctx);
  EXPECT_EQ(first.shadows_shown, 0) << "the first snapshot of a line is not an edit";
  // The edit: the cube moves away, in a new snapshot of the same line.
  scene after = before;
  after.shadow_data = std::make_shared<shadow_slot>();
  after.shadow_data->lineage = before.shadow_data->lineage;
  after.models[1].position.x = -2.0f;
  {
    std::lock_guard line(after.shadow_data->lineage->mutex);
    after.shadow_data->lineage->unshown.push_back(after.shadow_data->made);
  }
  frame_stats stats = render_frame(after, above, {&out, nullptr}, ctx);
  EXPECT_EQ(stats.shadows_shown, 0);
  EXPECT_EQ(red_at(out, in_shadow), 26) << "the old shadow, while the new maps are built";
  for (int i = 0; i < 500 && stats.shadows_shown == 0; ++i) {
    std::this_thread::sleep_for(std::chrono::milliseconds(5));
    stats = render_frame(after, above, {&out, nullptr}, ctx);
  }
  ASSERT_EQ(stats.shadows_shown, 1);
  EXPECT_GT(stats.shadows_shown_ms[0], 0.0);
  EXPECT_GT(red_at(out, in_shadow), 200) << "the cube's shadow went with it";
  EXPECT_EQ(render_frame(after, above, {&out, nullptr}, ctx).shadows_shown, 0) << "shown once";
}

// The default level's maps, with its five lights and the sun, stay within
// the 64 MiB docs/performance.md allows them.
TEST(Shadows, TheDefaultLevelsMapsFitTheirBudget) {
  const scene s = default_level();
  const auto maps = shadow_maps::build(s, false);
  EXPECT_EQ(maps->light_count(), s.lights.size());
  EXPECT_LE(maps->bytes(), std::size_t(64) << 20);
}

// An edit's maps, built from the maps before it, are the maps a whole build
// makes: the column beside the hall's lamp moved by a metre.
// libtbb is not instrumented for ThreadSanitizer, which would take its tasks
// for races and run them slowly: there the builds run on the calling thread.
#if defined(__SANITIZE_THREAD__)
constexpr bool in_parallel = false;
#else
constexpr bool in_parallel = true;
#endif

TEST(Shadows, MapsBuiltFromTheLastOnesAreTheWholeBuildsMaps) {
  scene s = default_level();
  s.shadows = true;
  const auto before = shadow_maps::build(s, in_parallel);
  std::size_t column = 0;
  while (column < s.models.size() && s.models[column].position != glm::vec3(-6.4f, 0.0f, 2.6f)) ++column;
  ASSERT_LT(column, s.models.size()) << "the hall's column m2";
  s.models[column].position.x += 1.0f;
  const auto t0 = std::chrono::steady_clock::now();
  const auto kept = shadow_maps::build(s, in_parallel, {}, before.get());
  const auto t1 = std::chrono::steady_clock::now();
  const auto whole = shadow_maps::build(s, in_parallel);
  const auto t2 = std::chrono::steady_clock::now();
  std::printf("[ measures ] built from the last maps in %.1f ms, whole in %.1f ms\n",
              std::chrono::duration<double, std::milli>(t1 - t0).count(),
              std::chrono::duration<double, std::milli>(t2 - t1).count());
  ASSERT_EQ(kept->light_count(), whole->light_count());
  for (std::size_t l = 0; l < whole->light_count(); ++l) {
    for (std::size_t f = 0; f < 6; ++f) {
      EXPECT_EQ(kept->cube_of(l).faces[f]->depth, whole->cube_of(l).faces[f]->depth) << "light " << l;
      EXPECT_EQ(kept->cube_of(l).faces[f]->block_min, whole->cube_of(l).faces[f]->block_min) << "light " << l;
      EXPECT_EQ(kept->cube_of(l).faces[f]->block_max, whole->cube_of(l).faces[f]->block_max) << "light " << l;
    }
  }
  ASSERT_EQ(kept->sun().bands.size(), whole->sun().bands.size());
  for (std::size_t b = 0; b < whole->sun().bands.size(); ++b) {
    EXPECT_EQ(kept->sun().bands[b]->depth, whole->sun().bands[b]->depth) << "band " << b;
    EXPECT_EQ(kept->sun().bands[b]->block_min, whole->sun().bands[b]->block_min) << "band " << b;
  }
  for (std::size_t m = 0; m < s.models.size(); ++m) {
    const mesh* geometry = s.models[m].mesh.get();
    const auto* a = kept->coverage_of(m, geometry, 0);
    const auto* b = whole->coverage_of(m, geometry, 0);
    ASSERT_EQ(a == nullptr, b == nullptr);
    if (!a) continue;
    const std::size_t n = geometry->triangle_count() * (whole->light_count() + 1);
    EXPECT_TRUE(std::equal(a, a + n, b)) << "model " << m;
  }
  // Nothing moved: everything is shared.
  const auto again = shadow_maps::build(s, in_parallel, {}, kept.get());
  for (std::size_t l = 0; l <= again->light_count(); ++l) EXPECT_TRUE(again->kept_from_before(l)) << l;
  EXPECT_EQ(&again->cube_of(0), &kept->cube_of(0));
}

// The default level's hall from its spawn, with shadows, at a small size.
image default_level_frame(const scene& s, render_options options = {}) {
  render_context ctx(2, options);
  image out(320, 180);
  render_frame(s, camera{{-4.0f, 1.7f, 7.0f}, 0.0f, -6.0f}, {&out, nullptr}, ctx);
  return out;
}

// How many pixels of a and b differ by more than `by` in some channel.
int pixels_off(const image& a, const image& b, int by) {
  int off = 0;
  for (std::size_t i = 0; i < a.rgba.size(); i += 4)
    for (std::size_t c = 0; c < 3; ++c)
      if (std::abs(int(a.rgba[i + c]) - int(b.rgba[i + c])) > by) {
        ++off;
        break;
      }
  return off;
}

// The triangles the maps are sure of, drawn by the tile kernels with their
// corners' light, and the shading pass in lanes sparing the lookups the
// classification settled, give the frame that looks up every light at every
// pixel one by one: to the rounding of two ways of interpolating. (So a
// classification that says "lit" or "shadowed" where a lookup says otherwise
// fails here.)
TEST(Shadows, TheShortcutsDrawThePixelByPixelFrame) {
  scene s = default_level();
  s.shadows = true;
  render_options exact;
  exact.shadow_shortcuts = false;
  const image fast = default_level_frame(s), slow = default_level_frame(s, exact);
  EXPECT_LE(pixels_off(fast, slow, 2), 320 * 180 / 1000) << "at most 0.1% of pixels off by more than 2";
  // And shadows are drawn: without them, much of the hall differs.
  scene off = s;
  off.shadows = false;
  EXPECT_GT(pixels_off(default_level_frame(off), slow, 16), 320 * 180 / 20);
}

TEST(Shadows, PortableAndAvx2LanesShadeTheSamePixels) {
  using detail::simd_level;
  if (detail::detect_simd_support() != simd_level::avx2) GTEST_SKIP() << "this processor has no AVX2";
  scene s = default_level();
  s.shadows = true;
  detail::force_simd(simd_level::generic);
  const image generic = default_level_frame(s);
  detail::force_simd(simd_level::avx2);
  const image avx2 = default_level_frame(s);
  EXPECT_EQ(generic.rgba, avx2.rgba);
}

}  // namespace
}  // namespace roomcast::render
