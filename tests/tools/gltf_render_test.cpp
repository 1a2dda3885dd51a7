// A model written as glTF renders as the same mesh written as OBJ + MTL
// (tests/models/gltf, made by make_models.py there), each as the bare-model
// level of docs/rendering.md, within that page's bounds for comparing frames.
#include <sstream>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "renderer/image_compare.hpp"
#include "renderer/image_io.hpp"
#include "tests/test_support.hpp"
#include "tools/render_tool.hpp"

namespace roomcast::tools {
namespace {

using roomcast::test::models_dir;
using roomcast::test::temp_dir;

render::image render_model(const std::string& file, const temp_dir& out) {
  const auto model = models_dir() / "gltf" / file;
  const auto png = out.path() / (file + ".png");
  std::ostringstream o, e;
  const int status = run_render_tool(
      {model.string(), "--size", "320x240", "--frames", "1", "--threads", "1", "--out", png.string()}, o, e);
  EXPECT_EQ(status, 0) << e.str();
  auto img = render::read_png(png);
  EXPECT_TRUE(img) << (img ? "" : img.message());
  return img ? std::move(img).value() : render::image();
}

// The share of pixels that are not the background: the model is in view.
double covered(const render::image& img) {
  std::size_t n = 0;
  for (std::size_t i = 0; i < img.pixel_count(); ++i) {
    const auto* p = &img.rgba[i * 4];
    n += !(p[0] == 0x20 && p[1] == 0x24 && p[2] == 0x28);
  }
  return img.pixel_count() ? double(n) / double(img.pixel_count()) : 0.0;
}

// The glTF file and its OBJ twin, each as its bare-model level, differ by at
// most the bounds; the model covers at least `least_covered` of the picture.
void expect_alike(const std::string& gltf_file, const std::string& obj_file, double least_covered,
                  double min_psnr, double max_pct_over_16) {
  temp_dir out;
  const auto gltf = render_model(gltf_file, out), obj = render_model(obj_file, out);
  EXPECT_GT(covered(gltf), least_covered);
  auto d = render::compare_images(gltf, obj);
  ASSERT_TRUE(d) << d.message();
  EXPECT_GE(d->psnr_db, min_psnr);
  EXPECT_LE(d->pct_pixels_over_16, max_pct_over_16);
}

TEST(GltfRender, TexturedGlbMatchesItsObjWithinTheTexturedBounds) {
  expect_alike("crate.glb", "crate.obj", 0.1, 32.0, 1.0);
}

TEST(GltfRender, NodeHierarchyGltfMatchesItsBakedObjWithinTheUntexturedBounds) {
  expect_alike("tower.gltf", "tower.obj", 0.03, 35.0, 0.5);
}

}  // namespace
}  // namespace roomcast::tools
