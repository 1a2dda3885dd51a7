// Model textures: the mip chain, what the OBJ/MTL loader makes of map_Kd and
// vt, and how the rasterizer samples them (docs/rendering.md "Textures on
// models").
#include "renderer/texture.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include "codecs/image_encoders.hpp"
#include "level/scene_builder.hpp"
#include "renderer/obj_loader.hpp"
#include "renderer/rasterizer.hpp"
#include "renderer/tile_raster.hpp"
#include "tests/test_support.hpp"

namespace roomcast::render {
namespace {

using roomcast::test::temp_dir;

// An image of w x h from a function of (x, y) (y = 0 the top row) to RGB.
template <class Fn>
image make_image(int w, int h, Fn rgb) {
  image img(w, h);
  for (int y = 0; y < h; ++y)
    for (int x = 0; x < w; ++x) {
      const std::array<int, 3> c = rgb(x, y);
      std::uint8_t* p = img.pixel(x, y);
      p[0] = std::uint8_t(c[0]);
      p[1] = std::uint8_t(c[1]);
      p[2] = std::uint8_t(c[2]);
      p[3] = 255;
    }
  return img;
}

std::array<int, 3> rgb_of(std::uint32_t texel) {
  return {int(texel & 0xff), int((texel >> 8) & 0xff), int((texel >> 16) & 0xff)};
}

std::array<int, 3> rgb_at(const image& img, int x, int y) {
  const std::uint8_t* p = img.pixel(x, y);
  return {p[0], p[1], p[2]};
}

bool any_warning_contains(const loaded_mesh& lm, const std::string& part) {
  for (const auto& w : lm.warnings)
    if (w.find(part) != std::string::npos) return true;
  return false;
}

std::string png_of(const image& img) {
  auto bytes = encode_png(img);
  EXPECT_TRUE(bytes.ok());
  return std::string(bytes->begin(), bytes->end());
}

// A 1 x 1 square facing +Z at z = -1 with (u, v) from (0, 0) at its
// bottom-left to (uv_max, uv_max) at its top-right, textured by `tex_name`.
std::string square_obj(float uv_max = 1.0f) {
  const std::string m = std::to_string(uv_max);
  return "mtllib m.mtl\nusemtl t\nv -1 -1 -1\nv 1 -1 -1\nv 1 1 -1\nv -1 1 -1\nvt 0 0\nvt " + m + " 0\nvt " +
         m + " " + m + "\nvt 0 " + m + "\nvn 0 0 1\nf 1/1/1 2/2/1 3/3/1 4/4/1\n";
}

TEST(Texture, MipChainHalvesWithSizesRoundedDownToOnePixel) {
  const image img = make_image(5, 3, [](int x, int y) { return std::array<int, 3>{x * 40, y * 100, 7}; });
  const texture t = make_texture(img);
  ASSERT_EQ(t.levels.size(), 3u);
  EXPECT_EQ(t.levels[1].width, 2);
  EXPECT_EQ(t.levels[1].height, 1);
  EXPECT_EQ(t.levels[2].width, 1);
  EXPECT_EQ(t.levels[2].height, 1);
  // Level 0 is the image bottom row first: its row 0 is the image's row 2.
  EXPECT_EQ(rgb_of(t.texels_of(0)[0]), (std::array<int, 3>{0, 200, 7}));
  // Level 1's first texel: the mean of x 0..1 of texture rows 0..1 (image rows 2 and 1).
  EXPECT_EQ(rgb_of(t.texels_of(1)[0]), (std::array<int, 3>{20, 150, 7}));
  EXPECT_EQ(t.bytes(), (15u + 2u + 1u) * 4u);
}

TEST(TextureLoading, MapKdAndVtAreKeptAndOneFileIsDecodedOnce) {
  temp_dir dir;
  dir.write("checker.png", png_of(make_image(4, 2, [](int x, int) {
              return std::array<int, 3>{x * 60, 0, 0};
            })));
  dir.write("m.mtl", "newmtl t\nKd 1 1 1\nmap_Kd checker.png\nnewmtl u\nKd 1 0 0\nmap_Kd checker.png\n");
  const auto obj = square_obj(2.0f) + "usemtl u\nf 1/1/1 3/3/1 4/4/1\n";
  const auto r = load_obj(dir.write("model.obj", obj));
  ASSERT_TRUE(r.ok()) << r.message();
  const mesh& m = *r->mesh;
  EXPECT_TRUE(m.textured());
  ASSERT_EQ(m.uvs.size(), m.positions.size());
  ASSERT_EQ(m.material_textures.size(), 3u);
  ASSERT_NE(m.material_textures[1], nullptr);
  EXPECT_EQ(m.material_textures[1], m.material_textures[2]);
  EXPECT_EQ(m.material_textures[1]->width(), 4);
  EXPECT_EQ(m.material_texture_names[1], "checker.png");
  EXPECT_EQ(m.texture_bytes(), m.material_textures[1]->bytes());
  EXPECT_NE(std::find(m.uvs.begin(), m.uvs.end(), glm::vec2(2.0f, 2.0f)), m.uvs.end());
  EXPECT_NE(std::find(m.uvs.begin(), m.uvs.end(), glm::vec2(2.0f, 0.0f)), m.uvs.end());
  EXPECT_TRUE(r->warnings.empty()) << r->warnings.front();
}

TEST(TextureLoading, JpegTexturesAreRead) {
  temp_dir dir;
  const image img = make_image(16, 16, [](int, int) { return std::array<int, 3>{200, 100, 50}; });
  std::vector<std::uint8_t> jpeg;
  jpeg_encoder encoder;
  ASSERT_TRUE(encoder.encode(img, 95, jpeg).ok());
  dir.write("wall.JPG", std::string(jpeg.begin(), jpeg.end()));
  dir.write("m.mtl", "newmtl t\nmap_Kd wall.JPG\n");
  const auto r = load_obj(dir.write("model.obj", square_obj()));
  ASSERT_TRUE(r.ok()) << r.message();
  ASSERT_NE(r->mesh->material_textures[1], nullptr);
  const auto c = rgb_of(r->mesh->material_textures[1]->texels_of(0)[0]);
  EXPECT_NEAR(c[0], 200, 3);
  EXPECT_NEAR(c[1], 100, 3);
}

TEST(TextureLoading, ProblemsAreWarningsAndTheTrianglesUntextured) {
  temp_dir dir;
  dir.write("broken.png", "\x89PNG\r\n\x1a\nnot really");
  dir.write("big.png", png_of(make_image(64, 64, [](int, int) { return std::array<int, 3>{1, 2, 3}; })));
  dir.write("outside.png", png_of(make_image(2, 2, [](int, int) { return std::array<int, 3>{1, 2, 3}; })));
  dir.write("models/m.mtl",
            "newmtl missing\nmap_Kd nowhere.png\nnewmtl broken\nmap_Kd ../broken.png\n"
            "newmtl big\nmap_Kd ../big.png\nnewmtl gif\nmap_Kd ../picture.gif\n");
  obj_limits limits;
  limits.max_texture_pixels = 32 * 32;
  limits.max_texture_pixels_name = "the test's limit";
  limits.texture_root = dir.path();
  const auto r = load_obj(dir.write("models/model.obj", square_obj()), limits);
  ASSERT_TRUE(r.ok()) << r.message();
  EXPECT_FALSE(r->mesh->textured());
  EXPECT_TRUE(any_warning_contains(*r, "texture 'nowhere.png' of material 'missing' not loaded"));
  EXPECT_TRUE(any_warning_contains(*r, "texture '../broken.png' of material 'broken' not loaded: "));
  EXPECT_TRUE(any_warning_contains(*r, "(the test's limit)"));
  EXPECT_TRUE(any_warning_contains(*r, "not a PNG or JPEG file"));

  // Outside the texture root: not read, whatever is there.
  dir.write("models/n.mtl", "newmtl t\nmap_Kd ../outside.png\n");
  std::string obj = square_obj();
  obj.replace(obj.find("m.mtl"), 5, "n.mtl");
  limits.texture_root = dir.path() / "models";
  const auto outside = load_obj(dir.write("models/n.obj", obj), limits);
  ASSERT_TRUE(outside.ok()) << outside.message();
  EXPECT_FALSE(outside->mesh->textured());
  EXPECT_TRUE(any_warning_contains(*outside, "lies outside the levels folder"));
}

TEST(TextureLoading, TextureOptionsAreIgnoredWithAWarning) {
  temp_dir dir;
  dir.write("t.png", png_of(make_image(2, 2, [](int, int) { return std::array<int, 3>{9, 9, 9}; })));
  dir.write("m.mtl", "newmtl t\nKd 1 1 1\nmap_Kd -s 2 2 1 -clamp on t.png\n");
  const auto r = load_obj(dir.write("model.obj", square_obj()));
  ASSERT_TRUE(r.ok()) << r.message();
  EXPECT_TRUE(r->mesh->textured());
  EXPECT_TRUE(any_warning_contains(*r, "m.mtl: line 3: map_Kd options ignored"));
}

// Renders the square of square_obj(uv_max) with `tex` filling most of a
// 64 x 64 frame: ambient light 1, so each pixel is texel x colour.
// `model` drawn so, with `override` as its instance's texture override.
image draw_model(std::shared_ptr<const mesh> model, glm::vec3 color = glm::vec3(1.0f),
                 std::shared_ptr<const texture> override = nullptr) {
  scene s;
  s.ambient = 1.0f;
  model_instance m;
  m.mesh = std::move(model);
  m.pivot = pivot_mode::origin;
  m.color = color;
  m.texture_override = std::move(override);
  s.models.push_back(m);
  s.fov = 90.0f;
  render_context ctx(1);
  image frame(64, 64);
  render_frame(s, camera{{0, 0, 0}, 0, 0}, {&frame, nullptr}, ctx);
  return frame;
}

// The square of square_obj(uv_max) textured with `tex` by its MTL.
std::shared_ptr<const mesh> textured_square(const image& tex, float uv_max) {
  temp_dir dir;
  dir.write("t.png", png_of(tex));
  dir.write("m.mtl", "newmtl t\nKd 1 1 1\nmap_Kd t.png\n");
  const auto r = load_obj(dir.write("model.obj", square_obj(uv_max)));
  EXPECT_TRUE(r.ok()) << r.message();
  return r.ok() ? r->mesh : nullptr;
}

image draw_square(const image& tex, float uv_max, glm::vec3 color = glm::vec3(1.0f)) {
  return draw_model(textured_square(tex, uv_max), color);
}

std::array<int, 3> solid(int r, int g, int b) {
  return {r, g, b};
}

TEST(TextureSampling, VZeroIsTheImagesBottomAndTheTexelModulatesTheColour) {
  // Top half red, bottom half blue.
  const image tex = make_image(8, 8, [](int, int y) {
    return y < 4 ? std::array<int, 3>{255, 0, 0} : std::array<int, 3>{0, 0, 255};
  });
  const image f = draw_square(tex, 1.0f, glm::vec3(0.5f, 1.0f, 1.0f));
  EXPECT_EQ(rgb_at(f, 32, 8), (std::array<int, 3>{128, 0, 0}));
  EXPECT_EQ(rgb_at(f, 32, 56), (std::array<int, 3>{0, 0, 255}));
}

TEST(TextureSampling, CoordinatesRepeat) {
  // Left half white, right half black, repeated twice across the square.
  const image tex = make_image(8, 8, [](int x, int) {
    return x < 4 ? std::array<int, 3>{255, 255, 255} : std::array<int, 3>{0, 0, 0};
  });
  const image f = draw_square(tex, 2.0f);
  // The square spans pixels 0..63; each quarter is one half of the image.
  EXPECT_EQ(rgb_at(f, 6, 32), (std::array<int, 3>{255, 255, 255}));
  EXPECT_EQ(rgb_at(f, 22, 32), (std::array<int, 3>{0, 0, 0}));
  EXPECT_EQ(rgb_at(f, 38, 32), (std::array<int, 3>{255, 255, 255}));
  EXPECT_EQ(rgb_at(f, 54, 32), (std::array<int, 3>{0, 0, 0}));
}

TEST(TextureSampling, MinificationAveragesThroughTheMipChain) {
  // A one-texel checker shown 32 times over 64 pixels: two texels a pixel,
  // so level 1 (uniform grey) is what is seen, not the checker.
  const image tex = make_image(64, 64, [](int x, int y) {
    const int c = (x + y) % 2 ? 255 : 0;
    return std::array<int, 3>{c, c, c};
  });
  const image f = draw_square(tex, 2.0f);
  for (int x = 20; x < 44; x += 3) EXPECT_NEAR(rgb_at(f, x, 30)[0], 128, 2) << "x " << x;
}

TEST(TextureOverride, ReplacesTheMaterialsTexture) {
  const image red = make_image(4, 4, [](int, int) { return solid(255, 0, 0); });
  const image stripes =
      make_image(8, 8, [](int x, int) { return x < 4 ? solid(0, 255, 0) : solid(0, 0, 255); });
  const auto square = textured_square(red, 1.0f);
  ASSERT_NE(square, nullptr);
  EXPECT_EQ(rgb_at(draw_model(square), 16, 32), solid(255, 0, 0));
  const auto over = std::make_shared<const texture>(make_texture(stripes));
  const image f = draw_model(square, glm::vec3(1.0f), over);
  EXPECT_EQ(rgb_at(f, 16, 32), solid(0, 255, 0));
  EXPECT_EQ(rgb_at(f, 48, 32), solid(0, 0, 255));
}

TEST(TextureOverride, TexturesAnUntexturedModelOnlyWhereItHasVt) {
  // The square's lower-right triangle has vt, its upper-left one none; no MTL.
  const auto r = load_obj_from_string(
      "v -1 -1 -1\nv 1 -1 -1\nv 1 1 -1\nv -1 1 -1\nvt 0 0\nvt 1 0\nvt 1 1\nvn 0 0 1\n"
      "f 1/1/1 2/2/1 3/3/1\nf 1//1 3//1 4//1\n",
      "half.obj", {});
  ASSERT_TRUE(r.ok()) << r.message();
  EXPECT_FALSE(r->mesh->textured());
  const image blue = make_image(4, 4, [](int, int) { return solid(0, 0, 255); });
  const auto over = std::make_shared<const texture>(make_texture(blue));
  const glm::vec3 grey(0.5f);
  const image plain = draw_model(r->mesh, grey);
  const image f = draw_model(r->mesh, grey, over);
  EXPECT_EQ(rgb_at(plain, 48, 48), solid(128, 128, 128));
  EXPECT_EQ(rgb_at(f, 48, 48), solid(0, 0, 128));      // lower right: texel x colour
  EXPECT_EQ(rgb_at(f, 16, 16), solid(128, 128, 128));  // upper left: no vt, untouched
}

// The textured test models, placed as the default level's rooms would:
// floor and panel, Spot standing on it.
scene textured_scene() {
  level::asset_store assets(test::models_dir());
  scene s;
  s.ambient = 0.2f;
  s.sun = sun_light{{-0.5f, -1.0f, -0.3f}, 0.7f, glm::vec3(1.0f)};
  s.lights.push_back({{1, 2, 1}, 4, {1.0f, 0.9f, 0.8f}});
  auto floor = assets.mesh(test::models_dir() / "textured-floor.obj");
  auto spot = assets.mesh(test::models_dir() / "spot-textured.obj");
  EXPECT_TRUE(floor.ok() && spot.ok());
  if (!floor.ok() || !spot.ok()) return s;
  model_instance f;
  f.mesh = *floor;
  f.color = glm::vec3(1.0f);
  f.id = 1;
  s.models.push_back(f);
  model_instance sp;
  sp.mesh = *spot;
  sp.position = {0.5f, 0.0f, -1.0f};
  sp.rotation = {0, 30, 0};
  sp.color = glm::vec3(1.0f);
  sp.id = 2;
  s.models.push_back(sp);
  return s;
}

TEST(TextureSampling, PortableAndAvx2KernelsDrawTheSamePixels) {
  using detail::simd_level;
  if (detail::detect_simd_support() != simd_level::avx2) GTEST_SKIP() << "this processor has no AVX2";
  const scene s = textured_scene();
  ASSERT_EQ(s.models.size(), 2u);
  // Eye height, grazing the floor, close to Spot, and from above.
  const camera cams[] = {
      {{0, 1.7f, 4}, 0, -5}, {{0, 0.2f, 9}, 0, -1}, {{0.6f, 0.8f, 0.2f}, 10, -20}, {{3, 5, 3}, 45, -50}};
  for (const camera& cam : cams) {
    render_context ctx(2);
    image generic(333, 201), avx2(333, 201);
    std::vector<std::uint32_t> generic_ids, avx2_ids;
    detail::force_simd(simd_level::generic);
    render_frame(s, cam, {&generic, &generic_ids}, ctx);
    detail::force_simd(simd_level::avx2);
    render_frame(s, cam, {&avx2, &avx2_ids}, ctx);
    EXPECT_EQ(generic.rgba, avx2.rgba)
        << "camera at " << cam.position.x << "," << cam.position.y << "," << cam.position.z;
    EXPECT_EQ(generic_ids, avx2_ids);
    EXPECT_GT(
        std::count(avx2_ids.begin(), avx2_ids.end(), 1u) + std::count(avx2_ids.begin(), avx2_ids.end(), 2u),
        5000);
  }
}

}  // namespace
}  // namespace roomcast::render
