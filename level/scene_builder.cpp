#include "level/scene_builder.hpp"

#include <algorithm>
#include <cctype>
#include <optional>
#include <set>
#include <utility>

#include "level/level_files.hpp"
#include "level/names.hpp"

namespace roomcast::level {
namespace {

glm::vec3 to_vec3(const vec3& v) {
  return {float(v[0]), float(v[1]), float(v[2])};
}
glm::vec3 to_color(const rgb& c) {
  return glm::vec3(c.r, c.g, c.b) / 255.0f;
}

render::pivot_mode to_pivot(const std::string& p) {
  if (p == "center") return render::pivot_mode::center;
  if (p == "origin") return render::pivot_mode::origin;
  return render::pivot_mode::base;
}

// The rule resolve_level reads a bare OBJ level by (level/names.hpp).
bool has_obj_extension(const std::filesystem::path& p) {
  return asset_kind_of(p.filename().string()) == asset_kind::model;
}

render::model_instance model_instance_of(const model_doc& m, std::shared_ptr<const render::mesh> mesh) {
  render::model_instance inst;
  inst.mesh = std::move(mesh);
  inst.position = to_vec3(m.position);
  inst.rotation = to_vec3(m.rotation);
  inst.scale = to_vec3(m.scale);
  inst.color = to_color(m.color);
  inst.pivot = to_pivot(m.pivot);
  inst.backface_cull = m.backface_cull;
  inst.collide = m.collide;
  inst.cast_shadows = m.cast_shadows;
  return inst;
}

render::sprite_instance sprite_instance_of(const sprite_doc& sp,
                                           std::shared_ptr<const render::image> texture) {
  render::sprite_instance inst;
  inst.texture = std::move(texture);
  inst.position = to_vec3(sp.position);
  inst.size = {float(sp.size[0]), float(sp.size[1])};
  inst.billboard = sp.billboard;
  inst.yaw = float(sp.yaw);
  return inst;
}

// The instances of list `key`: each document's asset, named by its field
// `field` and had with `load`, made an instance by `make` (one of the two
// above) with the picking id `id_bits | (index + 1)`. An asset that cannot be
// had is an error naming the element: "models[3].asset: ...".
template <class Doc, class Load, class Make, class Instance>
std::optional<error> add_instances(const std::vector<Doc>& docs, const std::string& key, const char* field,
                                   std::uint32_t id_bits, Load load, Make make, std::vector<Instance>& out) {
  out.reserve(docs.size());
  for (std::size_t i = 0; i < docs.size(); ++i) {
    auto named = load(docs[i]);
    if (!named.asset) return error{key + "[" + std::to_string(i) + "]." + field + ": " + named.message};
    Instance inst = make(docs[i], std::move(named.asset));
    inst.id = id_bits | std::uint32_t(i + 1);
    out.push_back(std::move(inst));
  }
  return std::nullopt;
}

// Each model's `texture` override, loaded (once per image, shared) into its
// instance. One that cannot be had is a warning and the model keeps its own
// textures: a level opens even when an image has gone missing.
void add_texture_overrides(const std::vector<model_doc>& docs, const std::filesystem::path& level_dir,
                           asset_store& assets, std::vector<render::model_instance>& models,
                           std::vector<std::string>& warnings) {
  for (std::size_t i = 0; i < docs.size(); ++i) {
    if (docs[i].texture.empty()) continue;
    auto named = assets.level_model_texture(level_dir, docs[i].texture);
    if (named.asset)
      models[i].texture_override = std::move(named.asset);
    else
      warnings.push_back("models[" + std::to_string(i) + "].texture: " + named.message +
                         "; drawn with the model's own textures");
  }
}

}  // namespace

result<built_scene> build_scene(const level_doc& level, const std::filesystem::path& level_dir,
                                asset_store& assets) {
  built_scene out;
  render::scene& s = out.scene;
  const auto mesh_of = [&](const model_doc& m) { return assets.level_mesh(level_dir, m.asset); };
  const auto texture_of = [&](const sprite_doc& sp) { return assets.level_texture(level_dir, sp.texture); };
  if (auto e = add_instances(level.models, "models", "asset", 0, mesh_of, model_instance_of, s.models))
    return *e;
  if (auto e = add_instances(level.sprites, "sprites", "texture", sprite_id_bit, texture_of,
                             sprite_instance_of, s.sprites))
    return *e;
  add_texture_overrides(level.models, level_dir, assets, s.models, out.warnings);
  for (const light_doc& l : level.lights)
    s.lights.push_back({to_vec3(l.position), float(l.power), to_color(l.color)});
  if (level.sun)
    s.sun =
        render::sun_light{to_vec3(level.sun->direction), float(level.sun->power), to_color(level.sun->color)};
  s.ambient = float(level.ambient);
  s.shadows = level.shadows;
  s.fov = float(level.fov);
  s.background = to_color(level.background);
  out.spawn = {to_vec3(level.spawn.position), float(level.spawn.yaw), float(level.spawn.pitch)};
  auto loader_warnings = assets.take_warnings();
  out.warnings.insert(out.warnings.begin(), loader_warnings.begin(), loader_warnings.end());
  return out;
}

std::uint64_t scene_triangles(const render::scene& scene) {
  std::uint64_t n = 0;
  for (const render::model_instance& m : scene.models)
    if (m.mesh) n += m.mesh->triangle_count();
  return n;
}

std::optional<std::string> over_level_triangles(const render::scene& scene, std::uint64_t limit) {
  const std::uint64_t n = scene_triangles(scene);
  if (n <= limit) return std::nullopt;
  return "the level would hold " + std::to_string(n) + " triangles, over the limit of " +
         std::to_string(limit) + " (the server's --max-level-triangles)";
}

std::uint64_t scene_texture_bytes(const render::scene& scene) {
  std::set<const render::texture*> seen;
  std::uint64_t bytes = 0;
  for (const render::model_instance& m : scene.models) {
    if (!m.mesh) continue;
    for (const auto& t : m.mesh->material_textures)
      if (t && seen.insert(t.get()).second) bytes += t->bytes();
    if (m.texture_override && seen.insert(m.texture_override.get()).second)
      bytes += m.texture_override->bytes();
  }
  return bytes;
}

std::optional<std::string> over_level_textures(const render::scene& scene, std::uint64_t limit) {
  const std::uint64_t bytes = scene_texture_bytes(scene);
  if (bytes <= limit) return std::nullopt;
  auto mib = [](std::uint64_t b) { return std::to_string((b + (1u << 20) - 1) >> 20); };
  return "the level's textures would take " + mib(bytes) + " MiB with their mipmaps, over the limit of " +
         mib(limit) + " MiB (max_level_texture_bytes)";
}

result<opened_level> open_level(const std::filesystem::path& file, asset_store& assets) {
  std::error_code ec;
  const auto abs = std::filesystem::weakly_canonical(std::filesystem::absolute(file, ec), ec);
  if (ec) return error{file.string() + ": " + ec.message()};
  opened_level out;
  out.level_dir = abs.parent_path();
  if (has_obj_extension(abs)) {
    auto mesh = assets.level_mesh(out.level_dir, abs.filename().string());
    if (!mesh.asset) return error{mesh.message};
    const render::aabb& b = mesh.asset->bounds;
    out.level =
        bare_obj_level(abs.filename().string(), {b.min.x, b.min.y, b.min.z}, {b.max.x, b.max.y, b.max.z});
    out.level.name = abs.stem().string();
    return out;
  }
  auto parsed = read_level_file(abs, assets.root());
  if (!parsed) return parsed.err();
  out.level = std::move(parsed->level);
  out.warnings = std::move(parsed->warnings);
  return out;
}

}  // namespace roomcast::level
