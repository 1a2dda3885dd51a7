#include "renderer/avatar.hpp"

#include <memory>
#include <string>

#include "renderer/obj_loader.hpp"

namespace roomcast::render {
namespace {

// An axis-aligned box as OBJ text: 8 vertices from `base` on, 6 quads.
void add_box(std::string& obj, int& base, float x0, float y0, float z0, float x1, float y1, float z1) {
  for (int i = 0; i < 8; ++i)
    obj += "v " + std::to_string(i & 1 ? x1 : x0) + " " + std::to_string(i & 2 ? y1 : y0) + " " +
           std::to_string(i & 4 ? z1 : z0) + "\n";
  static constexpr int faces[6][4] = {{0, 2, 3, 1}, {4, 5, 7, 6}, {0, 1, 5, 4},
                                      {2, 6, 7, 3}, {0, 4, 6, 2}, {1, 3, 7, 5}};
  for (const auto& f : faces)
    obj += "f " + std::to_string(base + f[0]) + " " + std::to_string(base + f[1]) + " " +
           std::to_string(base + f[2]) + " " + std::to_string(base + f[3]) + "\n";
  base += 8;
}

std::shared_ptr<const render::mesh> load(const std::string& obj, const char* name) {
  auto loaded = render::load_obj_from_string(obj, name, {});
  return loaded ? loaded->mesh : nullptr;
}

// The eye at the origin, looking toward -Z, in metres.
struct meshes {
  std::shared_ptr<const render::mesh> body, nose;
  meshes() {
    std::string obj;
    int base = 1;
    add_box(obj, base, -0.14f, -0.2f, -0.14f, 0.14f, 0.12f, 0.14f);  // head
    add_box(obj, base, -0.2f, -1.55f, -0.11f, 0.2f, -0.3f, 0.11f);   // body
    body = load(obj, "avatar body");
    // A pyramid from the face forward.
    nose = load(
        "v -0.05 -0.05 -0.14\nv 0.05 -0.05 -0.14\nv 0.05 0.05 -0.14\nv -0.05 0.05 -0.14\nv 0 0 -0.5\n"
        "f 1 2 3 4\nf 1 2 5\nf 2 3 5\nf 3 4 5\nf 4 1 5\n",
        "avatar nose");
  }
};

const meshes& avatar_meshes() {
  static const meshes m;  // built once, shared by every frame after
  return m;
}

}  // namespace

void add_avatars(render::scene& scene, std::span<const avatar_mark> avatars,
                 std::vector<render::outline_mark>& outlines) {
  const meshes& m = avatar_meshes();
  if (!m.body || !m.nose) return;
  for (std::size_t i = 0; i < avatars.size(); ++i) {
    const avatar_mark& a = avatars[i];
    const std::uint32_t id = avatar_id_bit | std::uint32_t(i + 1);
    render::model_instance part;
    part.position = a.camera.position;
    part.color = glm::vec3(a.r, a.g, a.b) / 255.0f;
    part.pivot = render::pivot_mode::origin;
    part.id = id;
    // Avatars are not part of the level: they neither cast nor are shadowed.
    part.cast_shadows = false;
    part.receive_shadows = false;
    part.mesh = m.body;
    part.rotation = {0.0f, a.camera.yaw, 0.0f};
    scene.models.push_back(part);
    part.mesh = m.nose;
    part.rotation = {a.camera.pitch, a.camera.yaw, 0.0f};
    scene.models.push_back(part);
    outlines.push_back({id, a.r, a.g, a.b});
  }
}

}  // namespace roomcast::render
