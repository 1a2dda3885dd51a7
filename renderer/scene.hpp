#pragma once

#include <chrono>
#include <cstdint>
#include <deque>
#include <memory>
#include <mutex>
#include <optional>
#include <vector>

#include <glm/vec2.hpp>
#include <glm/vec3.hpp>

#include "renderer/image.hpp"
#include "renderer/mesh.hpp"

namespace roomcast::render {

// Where a model's own origin sits before it is placed (docs/rendering.md "Geometry").
enum class pivot_mode { base, center, origin };

// The first-person camera of docs/protocol.md: degrees; yaw 0 looks toward -Z,
// positive yaw turns left, positive pitch looks up.
struct camera {
  glm::vec3 position{0.0f, 1.7f, 4.0f};
  float yaw = 0.0f;
  float pitch = 0.0f;
};

// One placed instance of a mesh.
struct model_instance {
  std::shared_ptr<const render::mesh> mesh;
  glm::vec3 position{0.0f};
  glm::vec3 rotation{0.0f};  // [rx, ry, rz] degrees, applied x, then y, then z
  glm::vec3 scale{1.0f};
  glm::vec3 color{200.0f / 255.0f};  // base colour, multiplied by each material's Kd
  pivot_mode pivot = pivot_mode::base;
  bool backface_cull = false;
  // Not drawn: whether walkers collide with it (the level's "collide"), kept
  // here so the collision world follows the same scene snapshots.
  bool collide = true;
  // In a scene with shadows: whether its triangles block light, and whether
  // its pixels are shadowed (off for what is not part of the level, such as
  // avatars, which are lit as in a frame without shadows).
  bool cast_shadows = true;
  bool receive_shadows = true;
  // Drawn instead of the materials' textures on every triangle with texture
  // coordinates (mesh::has_uv); null: the mesh's own textures.
  std::shared_ptr<const render::texture> texture_override;
  std::uint32_t id = 0;  // written to the id buffer (picking); 0 means none
  // Whether frames draw it: off for an object one client hides, or that a
  // pick passes through (a frozen one). Shadows do not read it: a hidden
  // model still casts its shadow, since it is still in the level.
  bool drawn = true;
};

struct point_light {
  glm::vec3 position{0.0f};
  float power = 5.0f;
  glm::vec3 color{1.0f};
};

// A light at infinity; `direction` is the way its light travels.
struct sun_light {
  glm::vec3 direction{0.0f, -1.0f, 0.0f};
  float power = 0.0f;
  glm::vec3 color{1.0f};
};

// A textured upright quad, its bottom centre at `position`.
struct sprite_instance {
  std::shared_ptr<const image> texture;
  glm::vec3 position{0.0f};
  glm::vec2 size{1.0f, 1.0f};
  bool billboard = true;  // turned about +Y to face the camera
  float yaw = 0.0f;       // without billboard: the way it faces (0 faces +Z)
  std::uint32_t id = 0;
  bool drawn = true;  // as model_instance::drawn
};

class shadow_maps;  // renderer/shadow_maps.hpp
struct scene;

// The shadow maps built last for a line of scene snapshots, each made by an
// edit from the one before (a session's): a new snapshot's frames are drawn
// with them, its shadows a little behind, while its own are built in the
// background, one build at a time. Lives as long as the line's snapshots.
struct shadow_lineage {
  std::mutex mutex;
  std::shared_ptr<const shadow_maps> latest;
  bool building = false;
  std::chrono::steady_clock::time_point building_made{};  // the snapshot being built's
  // The newest snapshot a frame wanted maps for while a build ran: the build
  // goes on to it as soon as it is done, without waiting for a frame.
  std::shared_ptr<const scene> wanted;
  // When each snapshot whose shadows no frame has shown yet was made, oldest
  // first: the first frame drawn with a snapshot's own maps shows them, and
  // those of every snapshot before it (see maps_for_frame::shown).
  std::deque<std::chrono::steady_clock::time_point> unshown;
};

// Where a scene keeps its shadow maps: made with the scene and shared by its
// copies (a frame's copy with avatars added), filled by the first shadowed
// frame that needs it and kept while the lights and the casting models stay
// as they were, so a walking camera redoes no per-light work.
struct shadow_slot {
  std::mutex mutex;
  std::chrono::steady_clock::time_point made = std::chrono::steady_clock::now();
  std::shared_ptr<const shadow_maps> maps;
  std::shared_ptr<shadow_lineage> lineage;  // null: frames wait for their own maps
};

// Everything a frame shows, as the renderer reads it. A snapshot: the server
// builds a new one per edit and frames in flight keep the one they started with.
struct scene {
  std::vector<model_instance> models;
  std::vector<sprite_instance> sprites;
  std::vector<point_light> lights;
  std::optional<sun_light> sun;
  float ambient = 0.0f;
  float fov = 60.0f;  // vertical, degrees
  glm::vec3 background{32.0f / 255.0f, 36.0f / 255.0f, 40.0f / 255.0f};
  bool shadows = false;  // docs/rendering.md "Shadows"
  std::shared_ptr<shadow_slot> shadow_data = std::make_shared<shadow_slot>();
};

}  // namespace roomcast::render
