#pragma once

#include <cstdint>
#include <filesystem>
#include <optional>
#include <string>
#include <vector>

#include "common/result.hpp"
#include "level/asset_store.hpp"
#include "level/level.hpp"
#include "renderer/scene.hpp"

namespace roomcast::level {

// A level document turned into what the renderer draws.
struct built_scene {
  render::scene scene;
  render::camera spawn;
  std::vector<std::string> warnings;
};

// Loads every asset the level names (relative to `level_dir`, which lies
// under the store's root) and builds the renderer's scene. Picking ids are
// the model's index + 1 and, for sprites, sprite_id_bit | (index + 1).
inline constexpr std::uint32_t sprite_id_bit = 0x80000000u;
result<built_scene> build_scene(const level_doc& level, const std::filesystem::path& level_dir,
                                asset_store& assets);

// The triangles a scene holds: each model's mesh, once per model using it.
std::uint64_t scene_triangles(const render::scene& scene);
// Why a level with this scene is over `limit` triangles (the server's
// --max-level-triangles), or none when it is not.
std::optional<std::string> over_level_triangles(const render::scene& scene, std::uint64_t limit);

// The memory a level's model textures may take, each distinct texture (with
// its mip chain) counted once however many models use it.
inline constexpr std::uint64_t max_level_texture_bytes = 512ull << 20;
std::uint64_t scene_texture_bytes(const render::scene& scene);
// Why a level with this scene holds more texture memory than `limit`, or none.
std::optional<std::string> over_level_textures(const render::scene& scene,
                                               std::uint64_t limit = max_level_texture_bytes);

// A level file (.json) or an OBJ standing for the bare-OBJ level
// (docs/rendering.md), read from under the store's root.
struct opened_level {
  level_doc level;
  std::filesystem::path level_dir;
  std::vector<std::string> warnings;
};
result<opened_level> open_level(const std::filesystem::path& file, asset_store& assets);

}  // namespace roomcast::level
