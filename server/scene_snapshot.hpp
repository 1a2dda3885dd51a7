#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "renderer/scene.hpp"

namespace roomcast::server {

// One immutable state of a session's scene, as frames render it. Shared by
// every frame in flight (meshes and textures are shared_ptr, so a copy is cheap).
struct scene_snapshot {
  render::scene scene;
  std::uint64_t version = 0;
  // The level ids of scene.models[i] and scene.sprites[i], for picking.
  std::vector<std::string> model_ids;
  std::vector<std::string> sprite_ids;
};

}  // namespace roomcast::server
