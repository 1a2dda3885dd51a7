#include "fuzz/drivers.hpp"

#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <optional>
#include <random>
#include <stdexcept>
#include <variant>

#include <boost/json/parse.hpp>
#include <boost/json/serialize.hpp>

#include "codecs/image_encoders.hpp"
#include "level/asset_store.hpp"
#include "level/edit_ops.hpp"
#include "level/level.hpp"
#include "level/level_reader.hpp"
#include "level/level_writer.hpp"
#include "renderer/gltf_loader.hpp"
#include "renderer/image.hpp"
#include "renderer/obj_loader.hpp"
#include "renderer/rasterizer.hpp"
#include "renderer/scene.hpp"
#include "server/session/messages.hpp"
#include "server/session/protocol.hpp"

namespace roomcast::fuzz {
namespace {

namespace fs = std::filesystem;
namespace json = boost::json;
using namespace roomcast::server;

// A broken promise: says which, and crashes so the fuzzer keeps the input.
[[noreturn]] void broken(const char* what) {
  std::fprintf(stderr, "fuzz driver: %s\n", what);
  std::abort();
}

void expect(bool ok, const char* what) {
  if (!ok) broken(what);
}

// A temporary folder for the life of the process, removed at exit.
class scratch_dir {
 public:
  scratch_dir() {
    std::random_device rd;
    const fs::path base = fs::temp_directory_path();
    for (int attempt = 0; attempt < 100 && path_.empty(); ++attempt) {
      fs::path p = base / ("roomcast-fuzz-" + std::to_string(rd()));
      if (fs::create_directory(p)) path_ = p;
    }
    if (path_.empty()) throw std::runtime_error("cannot create a temporary folder");
  }
  ~scratch_dir() {
    std::error_code ec;
    fs::remove_all(path_, ec);
  }
  scratch_dir(const scratch_dir&) = delete;
  scratch_dir& operator=(const scratch_dir&) = delete;

  const fs::path& path() const { return path_; }

  void write(const std::string& name, std::string_view text) const {
    std::ofstream out(path_ / name, std::ios::binary | std::ios::trunc);
    out.write(text.data(), static_cast<std::streamsize>(text.size()));
    if (!out) throw std::runtime_error("cannot write " + (path_ / name).string());
  }

 private:
  fs::path path_;
};

// A level of one of each thing, with its assets in a temporary folder, for
// the edits run_protocol applies: every op has an object to act on.
struct edit_world {
  scratch_dir dir;
  level::asset_store assets{write_assets(dir)};
  level::edit_context ctx{assets, assets.root()};
  level::level_doc level = make_level();

  static fs::path write_assets(const scratch_dir& d) {
    d.write("a.obj", "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n");
    render::image texture(2, 2);
    for (auto& b : texture.rgba) b = 255;
    auto png = render::encode_png(texture);
    if (!png) throw std::runtime_error("cannot encode a PNG: " + png.message());
    d.write("t.png", std::string_view(reinterpret_cast<const char*>(png->data()), png->size()));
    return d.path();
  }

  static level::level_doc make_level() {
    level::level_doc l;
    l.name = "fuzz";
    level::model_doc m;
    m.id = "m1";
    m.asset = "a.obj";
    l.models.push_back(m);
    level::sprite_doc s;
    s.id = "s1";
    s.texture = "t.png";
    s.position = {1, 0, 1};
    s.target = level::vec3{2, 0, 2};
    l.sprites.push_back(s);
    level::light_doc li;
    li.id = "l1";
    li.position = {0, 2, 0};
    l.lights.push_back(li);
    l.sun = level::sun_doc{};
    return l;
  }
};

edit_world& world() {
  static edit_world w;
  return w;
}

// A saved level reads back as the same document, and saves as the same bytes.
void expect_round_trip(const level::level_doc& level) {
  const std::string text = level::serialize_level(level);
  auto again = level::parse_level(text, "");
  expect(again.ok(), "a serialized level does not parse");
  expect(again->level == level, "a serialized level reads back as another document");
  expect(level::serialize_level(again->level) == text, "a level read back serializes to other bytes");
}

void check_edit(const edit_cmd& cmd) {
  edit_world& w = world();
  level::id_counters ids;
  ids.observe(w.level);
  level::edit_result r = level::apply_edit(w.level, cmd.op, ids, w.ctx);
  w.assets.take_warnings();
  const auto* applied = std::get_if<level::applied_edit>(&r);
  if (!applied) {
    expect(!std::get<level::edit_failure>(r).message.empty(), "an edit failed without a message");
    return;
  }
  expect_round_trip(applied->level);
  // The inverse takes the level back; undo runs it as a trusted op.
  level::id_counters undo_ids = ids;
  level::edit_result back = level::apply_edit(applied->level, applied->inverse, undo_ids, w.ctx, true);
  w.assets.take_warnings();
  const auto* undone = std::get_if<level::applied_edit>(&back);
  if (!undone) {
    std::fprintf(stderr, "inverse refused: %s\n", std::get<level::edit_failure>(back).message.c_str());
    broken("the inverse of an applied edit is refused");
  }
  expect(undone->level == w.level, "the inverse of an edit does not restore the level");
}

}  // namespace

outcome run_protocol(std::string_view input) {
  parse_result r = parse_client_message(input);
  if (const auto* e = std::get_if<protocol_error>(&r)) {
    expect(!e->message.empty(), "a protocol error without a message");
    // The reply the server sends must itself be JSON.
    boost::system::error_code ec;
    json::parse(error_message(*e), ec);
    expect(!ec, "an error reply is not valid JSON");
    return {false, e->message};
  }
  const auto& m = std::get<client_message>(r);
  if (const auto* view = std::get_if<view_cmd>(&m.cmd)) {
    const view_settings v = apply(view_settings{}, *view);
    expect(v.width >= min_view_width && v.width <= max_view_width && v.height >= min_view_height &&
               v.height <= max_view_height && v.quality >= 1 && v.quality <= 100 && v.max_fps >= 1 &&
               v.max_fps <= max_max_fps,
           "a view command outside the limits");
  } else if (const auto* edit = std::get_if<edit_cmd>(&m.cmd)) {
    check_edit(*edit);
  }
  return {true, {}};
}

outcome run_level(std::string_view input) {
  auto r = level::parse_level(input, "fuzz.json");
  if (!r) {
    expect(!r.message().empty(), "a level error without a message");
    return {false, r.message()};
  }
  expect_round_trip(r->level);
  // The scene object of welcome reads back too (a bare scene object).
  const std::string scene = json::serialize(level::scene_to_json(r->level));
  auto again = level::parse_level(scene, "");
  expect(again.ok(), "a scene object does not parse");
  level::level_doc named = again->level;
  named.name = r->level.name;
  expect(named == r->level, "a scene object reads back as another document");
  return {true, {}};
}

namespace {

std::string_view bytes_of(const std::vector<std::uint8_t>& v) {
  return {reinterpret_cast<const char*>(v.data()), v.size()};
}

// The images run_obj's MTL may name, written once.
const scratch_dir& texture_dir() {
  static const scratch_dir dir;
  static const bool written = [] {
    render::image small(4, 4);
    for (std::size_t i = 0; i < small.rgba.size(); ++i) small.rgba[i] = std::uint8_t(i * 37);
    auto png = render::encode_png(small);
    render::jpeg_encoder jpeg;
    std::vector<std::uint8_t> jpg;
    auto big = render::encode_png(render::image(80, 80));
    if (!png || !big || !jpeg.encode(small, 90, jpg))
      throw std::runtime_error("cannot encode the test images");
    dir.write("good.png", bytes_of(*png));
    dir.write("good.jpg", bytes_of(jpg));
    dir.write("broken.png", bytes_of(*png).substr(0, png->size() / 2));
    dir.write("big.png", bytes_of(*big));
    // A buffer for a glTF's "uri": "buf.bin": one triangle, then indices 0 1 2.
    const float corners[9] = {0, 0, 0, 1, 0, 0, 0, 1, 0};
    const std::uint16_t indices[4] = {0, 1, 2, 0};
    std::string buffer(reinterpret_cast<const char*>(corners), sizeof corners);
    buffer.append(reinterpret_cast<const char*>(indices), sizeof indices);
    dir.write("buf.bin", buffer);
    return true;
  }();
  (void)written;
  return dir;
}

// Writes `text` as `name`, or removes the file for none; `last` is what was
// written before, so that an unchanged part is not written again (most
// mutations leave the MTL and the image alone).
void write_part(const scratch_dir& dir, const std::string& name, std::optional<std::string> text,
                std::optional<std::string>& last) {
  if (text == last) return;
  if (text) {
    dir.write(name, *text);
  } else {
    std::error_code ec;
    fs::remove(dir.path() / name, ec);
  }
  last = std::move(text);
}

// A mesh with a texture, drawn small from in front of its box: whatever the
// coordinates are (huge, not finite), the kernels must stay in bounds.
void draw_textured(const std::shared_ptr<const render::mesh>& m) {
  render::scene s;
  s.ambient = 1.0f;
  render::model_instance inst;
  inst.mesh = m;
  s.models.push_back(inst);
  render::render_context ctx(1);
  render::image frame(24, 16);
  render::render_frame(s, render::camera{{0.0f, 0.5f, 3.0f}, 0.0f, 0.0f}, {&frame, nullptr}, ctx);
}

// What the OBJ and glTF loaders promise of a mesh they give.
void check_mesh(const std::shared_ptr<const render::mesh>& mesh, const render::obj_limits& limits) {
  const render::mesh& m = *mesh;
  expect(m.triangle_count() > 0, "a mesh without triangles");
  expect(m.indices.size() % 3 == 0, "indices not in threes");
  expect(m.normals.size() == m.positions.size(), "not one normal per vertex");
  expect(m.triangle_material.size() == m.triangle_count(), "not one material per triangle");
  expect(!m.materials.empty(), "no default material");
  for (std::uint32_t i : m.indices) expect(i < m.positions.size(), "an index past the vertices");
  for (std::uint32_t i : m.triangle_material)
    expect(i < m.materials.size(), "a material index past the materials");
  for (const auto& p : m.positions)
    expect(std::isfinite(p.x) && std::isfinite(p.y) && std::isfinite(p.z), "a vertex that is not finite");
  expect(m.material_textures.size() == m.materials.size(), "not one texture slot per material");
  expect(m.material_texture_names.size() == m.materials.size(), "not one texture name per material");
  expect(m.uvs.empty() || m.uvs.size() == m.positions.size(), "not one (u, v) per vertex");
  for (const auto& t : m.material_textures) {
    if (!t) continue;
    expect(!t->levels.empty() && t->width() >= 1 && t->height() >= 1, "an empty texture");
    expect(std::uint64_t(t->width()) * std::uint64_t(t->height()) <= limits.max_texture_pixels,
           "a texture over the limit");
    const auto& last = t->levels.back();
    expect(last.width == 1 && last.height == 1, "a mip chain that does not end at 1x1");
    expect(std::size_t(last.offset) + 1 == t->texels.size(), "texels past the mip chain");
  }
  if (m.textured()) {
    expect(!m.uvs.empty(), "a textured mesh without (u, v)");
    draw_textured(mesh);
  }
}

}  // namespace

outcome run_obj(std::string_view input) {
  const scratch_dir& dir = texture_dir();
  static std::optional<std::string> written_mtl, written_image;
  std::string_view obj = input;
  std::optional<std::string> mtl, img;
  const std::size_t cut = input.find(obj_mtl_separator);
  if (cut != std::string_view::npos) {
    obj = input.substr(0, cut + 1);
    std::string_view rest = input.substr(cut + obj_mtl_separator.size());
    const std::size_t image_cut = rest.find(mtl_image_separator);
    if (image_cut != std::string_view::npos) {
      img = std::string(rest.substr(image_cut + mtl_image_separator.size()));
      rest = rest.substr(0, image_cut + 1);
    }
    mtl = std::string(rest);
  }
  write_part(dir, "m.mtl", std::move(mtl), written_mtl);
  if (img != written_image) {
    std::optional<std::string> again = img;
    write_part(dir, "img.png", std::move(img), written_image);
    std::optional<std::string> unused;
    write_part(dir, "img.jpg", std::move(again), unused);
  }
  render::obj_limits limits;
  limits.max_texture_pixels = 64 * 64;
  auto r = render::load_obj_from_string(std::string(obj), "fuzz.obj", dir.path(), limits);
  if (!r) {
    expect(!r.message().empty(), "an OBJ error without a message");
    return {false, r.message()};
  }
  check_mesh(r->mesh, limits);
  return {true, {}};
}

outcome run_gltf(std::string_view input) {
  const scratch_dir& dir = texture_dir();
  render::obj_limits limits;
  limits.max_texture_pixels = 64 * 64;
  limits.max_triangles = 1'000'000;
  const bool binary = input.size() >= 4 && input.substr(0, 4) == "glTF";
  auto r = render::load_gltf_from_memory(input, binary ? "fuzz.glb" : "fuzz.gltf", dir.path(), limits);
  if (!r) {
    expect(!r.message().empty(), "a glTF error without a message");
    return {false, r.message()};
  }
  check_mesh(r->mesh, limits);
  return {true, {}};
}

}  // namespace roomcast::fuzz
