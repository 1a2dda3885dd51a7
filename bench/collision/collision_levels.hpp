#pragma once

// The levels the collision benchmarks measure: the default level, and a
// ground mesh of n x n cells for a level of a million triangles.

#include "level/asset_store.hpp"
#include "renderer/scene.hpp"

namespace roomcast::bench {

// The default level's scene, its models' meshes from `assets`.
render::scene default_scene(level::asset_store& assets);

// A ground of n x n cells, two triangles each, gently rolling, 0.05 m cells.
render::scene ground_scene(int n);

}  // namespace roomcast::bench
