#pragma once

#include <cstdint>
#include <span>
#include <vector>

#include "renderer/outline.hpp"
#include "renderer/scene.hpp"

namespace roomcast::render {

// Another participant as a frame shows them: where their camera is and their colour.
struct avatar_mark {
  render::camera camera;
  std::uint8_t r = 255, g = 160, b = 0;
};

// Ids of avatars in the frame's id buffer, apart from models' and sprites'.
inline constexpr std::uint32_t avatar_id_bit = 0x40000000u;

// Appends each avatar to `scene` as models in its colour: a head at the
// camera and a body below it, turned to the camera's yaw, and a nose that
// points where the camera looks. Each avatar's rim goes into `outlines` in
// its colour, so it stands out in any light.
void add_avatars(render::scene& scene, std::span<const avatar_mark> avatars,
                 std::vector<render::outline_mark>& outlines);

}  // namespace roomcast::render
