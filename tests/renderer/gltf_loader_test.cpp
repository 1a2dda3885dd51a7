#include "renderer/gltf_loader.hpp"

#include <cmath>
#include <cstdint>
#include <cstring>
#include <fstream>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "tests/test_support.hpp"

namespace roomcast::render {
namespace {

namespace fs = std::filesystem;
using roomcast::test::models_dir;
using roomcast::test::temp_dir;

bool contains(const std::string& s, const std::string& part) {
  return s.find(part) != std::string::npos;
}

std::string base64(const std::string& bytes) {
  static const char* digits = "ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789+/";
  std::string out;
  for (std::size_t i = 0; i < bytes.size(); i += 3) {
    std::uint32_t v = std::uint32_t(std::uint8_t(bytes[i])) << 16;
    if (i + 1 < bytes.size()) v |= std::uint32_t(std::uint8_t(bytes[i + 1])) << 8;
    if (i + 2 < bytes.size()) v |= std::uint8_t(bytes[i + 2]);
    out += digits[(v >> 18) & 63];
    out += digits[(v >> 12) & 63];
    out += i + 1 < bytes.size() ? digits[(v >> 6) & 63] : '=';
    out += i + 2 < bytes.size() ? digits[v & 63] : '=';
  }
  return out;
}

template <class T>
void put(std::string& out, T v) {
  char b[sizeof v];
  std::memcpy(b, &v, sizeof v);
  out.append(b, sizeof v);
}

// One triangle's three float positions then three 16-bit indices (and two
// bytes of padding): the buffer every hand-written file below uses.
std::string triangle_bytes(float x0 = 0.0f) {
  std::string b;
  for (float f : {x0, 0.0f, 0.0f, 1.0f, 0.0f, 0.0f, 0.0f, 1.0f, 0.0f}) put(b, f);
  for (std::uint16_t i : {0, 1, 2, 0}) put(b, i);
  return b;
}

struct gltf_parts {
  std::string buffer_uri = "data:application/octet-stream;base64," + base64(triangle_bytes());
  std::string primitive_extra;  // inside the primitive
  std::string accessor_extra;   // inside the POSITION accessor
  std::string top_extra;        // at the top level
  int position_count = 3;
  int index_count = 3;
};

// A .gltf of one indexed triangle, with pieces put in for each refusal.
std::string gltf_text(const gltf_parts& p = {}) {
  return R"({"asset":{"version":"2.0"},"scene":0,"scenes":[{"nodes":[0]}],"nodes":[{"mesh":0}],
 "meshes":[{"primitives":[{"attributes":{"POSITION":0},"indices":1)" +
         p.primitive_extra + R"(}]}],
 "accessors":[{"bufferView":0,"componentType":5126,"count":)" +
         std::to_string(p.position_count) + R"(,"type":"VEC3")" + p.accessor_extra + R"(},
  {"bufferView":1,"componentType":5123,"count":)" +
         std::to_string(p.index_count) + R"(,"type":"SCALAR"}],
 "bufferViews":[{"buffer":0,"byteOffset":0,"byteLength":36},{"buffer":0,"byteOffset":36,"byteLength":8}],
 "buffers":[{"uri":")" +
         p.buffer_uri + R"(","byteLength":44}])" + p.top_extra + "}";
}

result<loaded_mesh> load_text(const std::string& text, const obj_limits& limits = {}) {
  temp_dir dir;
  return load_gltf(dir.write("m.gltf", text), limits);
}

TEST(GltfLoader, OneIndexedTriangleLoads) {
  auto m = load_text(gltf_text());
  ASSERT_TRUE(m) << m.message();
  EXPECT_EQ(m->mesh->triangle_count(), 1u);
  EXPECT_TRUE(m->warnings.empty());
  // No NORMAL: the OBJ rule's computed normal, +Z for this counter-clockwise triangle.
  EXPECT_NEAR(m->mesh->normals[0].z, 1.0f, 1e-6f);
}

TEST(GltfLoader, GlbMatchesItsObjTriangleForTriangle) {
  auto glb = load_gltf(models_dir() / "gltf" / "crate.glb");
  auto obj = load_obj(models_dir() / "gltf" / "crate.obj");
  ASSERT_TRUE(glb) << glb.message();
  ASSERT_TRUE(obj) << obj.message();
  EXPECT_EQ(glb->mesh->triangle_count(), 12u);
  EXPECT_EQ(glb->mesh->triangle_count(), obj->mesh->triangle_count());
  EXPECT_TRUE(glb->mesh->textured());
  EXPECT_EQ(glb->mesh->materials, obj->mesh->materials);
  ASSERT_TRUE(glb->mesh->material_textures[1]);
  EXPECT_EQ(glb->mesh->material_textures[1]->levels.size(), obj->mesh->material_textures[1]->levels.size());
  EXPECT_EQ(glb->mesh->bounds.min, obj->mesh->bounds.min);
  EXPECT_EQ(glb->mesh->bounds.max, obj->mesh->bounds.max);
  EXPECT_TRUE(glb->warnings.empty());
}

TEST(GltfLoader, NodeHierarchyIsBakedAsTheObjHasIt) {
  auto gltf = load_gltf(models_dir() / "gltf" / "tower.gltf");
  auto obj = load_obj(models_dir() / "gltf" / "tower.obj");
  ASSERT_TRUE(gltf) << gltf.message();
  ASSERT_TRUE(obj) << obj.message();
  EXPECT_EQ(gltf->mesh->triangle_count(), obj->mesh->triangle_count());
  for (int i = 0; i < 3; ++i) {
    EXPECT_NEAR(gltf->mesh->bounds.min[i], obj->mesh->bounds.min[i], 1e-5f);
    EXPECT_NEAR(gltf->mesh->bounds.max[i], obj->mesh->bounds.max[i], 1e-5f);
  }
  // Metallic and emission are read but not drawn: one warning names both.
  ASSERT_EQ(gltf->warnings.size(), 1u);
  EXPECT_TRUE(contains(gltf->warnings[0], "ignored (not drawn): emission, metallic/roughness"))
      << gltf->warnings[0];
}

TEST(GltfLoader, NonIndexedAndEightAndThirtyTwoBitIndicesAllLoad) {
  // tower.gltf holds a mesh of each; the triangle count is their sum.
  auto gltf = load_gltf(models_dir() / "gltf" / "tower.gltf");
  ASSERT_TRUE(gltf) << gltf.message();
  EXPECT_EQ(gltf->mesh->triangle_count(), 12u + 4u + 12u + 12u);
}

TEST(GltfLoader, DracoMeshoptAndOtherRequiredExtensionsAreRefusedByName) {
  for (const auto& [extension, shown] : std::vector<std::pair<std::string, std::string>>{
           {"KHR_draco_mesh_compression", "KHR_draco_mesh_compression (Draco compression)"},
           {"EXT_meshopt_compression", "EXT_meshopt_compression (meshopt compression)"},
           {"KHR_texture_transform", "KHR_texture_transform, which roomcast does not support"}}) {
    gltf_parts p;
    p.top_extra =
        R"(,"extensionsUsed":[")" + extension + R"("],"extensionsRequired":[")" + extension + R"("])";
    auto m = load_text(gltf_text(p));
    ASSERT_FALSE(m);
    EXPECT_TRUE(contains(m.message(), "it requires " + shown)) << m.message();
  }
}

TEST(GltfLoader, SparseAccessorsAreRefused) {
  gltf_parts p;
  p.accessor_extra =
      R"(,"sparse":{"count":1,"indices":{"bufferView":1,"componentType":5123},"values":{"bufferView":0}})";
  auto m = load_text(gltf_text(p));
  ASSERT_FALSE(m);
  EXPECT_TRUE(contains(m.message(), "sparse accessors are not supported")) << m.message();
}

TEST(GltfLoader, OtherPrimitiveModesAreRefusedByName) {
  for (const auto& [mode, name] :
       std::vector<std::pair<int, std::string>>{{1, "LINES"}, {5, "TRIANGLE_STRIP"}}) {
    gltf_parts p;
    p.primitive_extra = ",\"mode\":" + std::to_string(mode);
    auto m = load_text(gltf_text(p));
    ASSERT_FALSE(m);
    EXPECT_TRUE(contains(m.message(), "is in mode " + name + "; only TRIANGLES")) << m.message();
  }
}

TEST(GltfLoader, TrianglesOverTheLimitAreRefusedNamingTheSetting) {
  obj_limits limits;
  limits.max_triangles = 0;
  limits.max_triangles_name = "the server's --max-asset-triangles";
  auto m = load_text(gltf_text(), limits);
  ASSERT_FALSE(m);
  EXPECT_TRUE(contains(m.message(),
                       "1 triangles, over the limit of 0 triangles (the server's --max-asset-triangles)"))
      << m.message();
}

TEST(GltfLoader, BytesOverTheLimitAreRefusedCountingExternalBuffers) {
  obj_limits small;
  small.max_bytes = 100;
  auto whole = load_text(gltf_text(), small);
  ASSERT_FALSE(whole);
  EXPECT_TRUE(contains(whole.message(), "over the limit of 100 bytes")) << whole.message();

  temp_dir dir;
  dir.write("t.bin", triangle_bytes());
  gltf_parts p;
  p.buffer_uri = "t.bin";
  const auto file = dir.write("m.gltf", gltf_text(p));
  obj_limits limits;
  limits.max_bytes = fs::file_size(file) + 10;  // the file fits, not with its buffer
  auto m = load_gltf(file, limits);
  ASSERT_FALSE(m);
  EXPECT_TRUE(contains(m.message(), "with 't.bin' it is over the limit")) << m.message();
  limits.max_bytes = fs::file_size(file) + 44;
  EXPECT_TRUE(load_gltf(file, limits));
}

TEST(GltfLoader, AUriThatClimbsOutOfTheFolderIsRefused) {
  temp_dir outer;
  outer.write("secret.bin", triangle_bytes());
  const fs::path inner = outer.path() / "levels";
  fs::create_directories(inner);
  gltf_parts p;
  p.buffer_uri = "../secret.bin";
  std::ofstream(inner / "m.gltf") << gltf_text(p);
  auto m = load_gltf(inner / "m.gltf");
  ASSERT_FALSE(m);
  EXPECT_TRUE(contains(m.message(), "the URI '../secret.bin' leads out of the levels folder")) << m.message();
}

TEST(GltfLoader, AnExternalImageThatClimbsOutIsRefusedToo) {
  temp_dir outer;
  const fs::path inner = outer.path() / "levels";
  fs::create_directories(inner);
  fs::copy_file(models_dir() / "gltf" / "crate.png", outer.path() / "crate.png");
  gltf_parts p;
  p.top_extra = R"(,"images":[{"uri":"../crate.png"}],"textures":[{"source":0}],
    "materials":[{"pbrMetallicRoughness":{"baseColorTexture":{"index":0}}}])";
  std::ofstream(inner / "m.gltf") << gltf_text(p);
  auto m = load_gltf(inner / "m.gltf");
  ASSERT_FALSE(m);
  EXPECT_TRUE(contains(m.message(), "'../crate.png' leads out of the levels folder")) << m.message();
}

TEST(GltfLoader, FromMemoryWithoutAFolderAnExternalUriIsRefused) {
  gltf_parts p;
  p.buffer_uri = "t.bin";
  auto m = load_gltf_from_memory(gltf_text(p), "m.gltf", {});
  ASSERT_FALSE(m);
  EXPECT_TRUE(contains(m.message(), "a file on its own may name none")) << m.message();
}

TEST(GltfLoader, ANodeReachedTwiceIsRefused) {
  const std::string cyclic = R"({"asset":{"version":"2.0"},"scenes":[{"nodes":[0]}],
    "nodes":[{"children":[1]},{"children":[0]}]})";
  auto m = load_text(cyclic);
  ASSERT_FALSE(m);
  EXPECT_TRUE(contains(m.message(), "is reached twice")) << m.message();
}

TEST(GltfLoader, AnAccessorPastItsBufferIsRefused) {
  gltf_parts p;
  p.position_count = 4;  // 48 bytes in a view of 36
  auto m = load_text(gltf_text(p));
  ASSERT_FALSE(m);
  EXPECT_TRUE(
      contains(m.message(), "m.gltf: primitive 0 of mesh 0: POSITION: accessor 0 lies outside its buffer"))
      << m.message();
}

TEST(GltfLoader, AnIndexPastTheVerticesSkipsItsTriangleWithAWarning) {
  std::string b;
  for (float f : {0.f, 0.f, 0.f, 1.f, 0.f, 0.f, 0.f, 1.f, 0.f}) put(b, f);
  for (std::uint16_t i : {0, 1, 7, 0}) put(b, i);
  gltf_parts p;
  p.buffer_uri = "data:application/octet-stream;base64," + base64(b);
  auto m = load_text(gltf_text(p));
  ASSERT_FALSE(m);  // its only triangle
  EXPECT_TRUE(contains(m.message(), "no usable triangles")) << m.message();
}

TEST(GltfLoader, ANonFinitePositionIsRefused) {
  gltf_parts p;
  p.buffer_uri = "data:application/octet-stream;base64," + base64(triangle_bytes(std::nanf("")));
  auto m = load_text(gltf_text(p));
  ASSERT_FALSE(m);
  EXPECT_TRUE(contains(m.message(), "not a finite number")) << m.message();
}

TEST(GltfLoader, NotGltfIsAClearError) {
  for (const std::string& junk : {std::string("not json"), std::string("{}"), std::string("glTF\x02")}) {
    auto m = load_gltf_from_memory(junk, "junk.gltf", {});
    ASSERT_FALSE(m);
    EXPECT_TRUE(contains(m.message(), "junk.gltf: ")) << m.message();
  }
  auto glb = load_gltf_from_memory("glTF\x02\0\0\0", "junk.glb", {});
  EXPECT_FALSE(glb);
}

TEST(GltfLoader, ATextureOverThePixelLimitIsAWarningAndUntextured) {
  obj_limits limits;
  limits.max_texture_pixels = 15 * 15;
  limits.max_texture_pixels_name = "--max-texture-pixels";
  auto m = load_gltf(models_dir() / "gltf" / "crate.glb", limits);
  ASSERT_TRUE(m) << m.message();
  EXPECT_FALSE(m->mesh->textured());
  ASSERT_EQ(m->warnings.size(), 1u);
  EXPECT_TRUE(contains(m->warnings[0], "image 0 not loaded")) << m->warnings[0];
  EXPECT_TRUE(contains(m->warnings[0], "(--max-texture-pixels)")) << m->warnings[0];
}

TEST(GltfLoader, LoadModelPicksTheLoaderByExtension) {
  EXPECT_TRUE(is_gltf_name("a/B.GLB"));
  EXPECT_TRUE(is_gltf_name("x.gltf"));
  EXPECT_FALSE(is_gltf_name("x.obj"));
  auto glb = load_model(models_dir() / "gltf" / "crate.glb");
  auto obj = load_model(models_dir() / "gltf" / "crate.obj");
  ASSERT_TRUE(glb && obj);
  EXPECT_EQ(glb->mesh->triangle_count(), obj->mesh->triangle_count());
}

}  // namespace
}  // namespace roomcast::render
