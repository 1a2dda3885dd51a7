#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "collision/collision_world.hpp"
#include "level/level.hpp"
#include "renderer/handles.hpp"
#include "renderer/outline.hpp"
#include "renderer/scene.hpp"

namespace roomcast::server {

// One immutable state of a session's scene, as frames render it. Shared by
// every frame in flight (meshes and textures are shared_ptr, so a copy is cheap).
struct scene_snapshot {
  render::scene scene;
  std::uint64_t version = 0;
  // The level ids of scene.models[i], scene.sprites[i] and scene.lights[i], for picking.
  std::vector<std::string> model_ids;
  std::vector<std::string> sprite_ids;
  std::vector<std::string> light_ids;
  // The frozen objects' ids in the id buffer (a light's its marker's): a
  // pick passes through them (docs/protocol.md "Groups, hiding and freezing").
  std::vector<std::uint32_t> frozen;
  // Participants' selections, to outline: the object's id in the frame's id
  // buffer and the participant's colour. A light's id is its marker's
  // (render::light_id_bit), drawn only in frames that show light markers.
  struct selection_mark {
    std::string client_id;
    render::outline_mark mark;
  };
  std::vector<selection_mark> selections;
  // Every participant's camera, to draw as an avatar in the others' frames.
  struct avatar {
    std::string client_id;
    level::camera_doc camera;
    level::rgb color;
  };
  std::vector<avatar> avatars;
  // Counts the levels loaded into the session (load_level); when it changes,
  // everyone's camera goes to the new level's spawn.
  std::uint64_t level_generation = 0;
  level::camera_doc spawn;
  // The session's collision world, in line with `scene` when this snapshot
  // was made (one world for the session, updated in place: see scene_publisher).
  std::shared_ptr<const collision::world> collision;
};

}  // namespace roomcast::server
