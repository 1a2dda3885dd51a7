#pragma once

#include <array>
#include <cstddef>
#include <cstdint>
#include <optional>
#include <span>

#include "renderer/handles.hpp"
#include "renderer/scene.hpp"

namespace roomcast::level {

// What a pixel of a frame shows.
struct pick_hit {
  bool sprite = false;
  bool light = false;  // a light's marker
  std::optional<std::pair<render::handle_kind, render::handle_axis>> handle;
  std::size_t index = 0;  // into scene.models, scene.sprites or scene.lights
  // Where the ray through the pixel's centre first meets that object: the
  // nearest hit on the model's triangles or on the sprite's quad. None when
  // the ray just misses it (an edge pixel). On a light's marker: the light.
  // On a handle: the point of its axis nearest the ray, or where the ray
  // meets its plane (planes and rings), or its centre (the uniform box).
  std::optional<std::array<double, 3>> position;
};

// The handles of `kind` at the object whose frame id is `id` (a model's,
// sprite's or light's): a model's axes follow its rotation (render::handle_axes);
// sprites and lights only move, so they get translate. None for an unknown id.
render::handle_set handles_at(const render::scene& s, std::uint32_t id, render::handle_kind kind);

// The handles of a selection of several objects (frame ids as handles_at
// takes them): at the mean of their positions, along the world axes, of
// `kind` when one of them is a model (else translate, all that lights and
// sprites do). One id is handles_at's; none when no id is known.
render::handle_set handles_around(const render::scene& s, std::span<const std::uint32_t> ids,
                                  render::handle_kind kind);

// The object whose picking id is `id` (the id buffer's value at (x, y) of a
// width x height frame of `s` seen from `cam`, drawn with `handles`); none
// for 0 or an unknown id.
std::optional<pick_hit> pick(const render::scene& s, const render::camera& cam, int width, int height, int x,
                             int y, std::uint32_t id, const render::handle_set& handles = {});

}  // namespace roomcast::level
