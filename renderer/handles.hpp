#pragma once

#include <array>
#include <cstdint>
#include <optional>
#include <span>
#include <string_view>
#include <vector>

#include <glm/vec3.hpp>

#include "renderer/image.hpp"
#include "renderer/scene.hpp"

namespace roomcast::render {

// The editing handles a frame may show at a selection (docs/rendering.md "Handles").
enum class handle_kind { none, translate, rotate, scale };

// A handle's part: one axis, the plane of two, or the uniform centre (scale).
enum class handle_axis { x, y, z, xy, yz, xz, xyz };

std::string_view to_string(handle_kind kind);
std::string_view to_string(handle_axis axis);
std::optional<handle_kind> parse_handle_kind(std::string_view name);

// Where the handles stand: their centre and the world directions of their
// three axes (unit vectors; world axes for translate, the model's own
// for scale, the Euler gimbal for rotate, see handle_axes).
struct handle_set {
  handle_kind kind = handle_kind::none;
  glm::dvec3 centre{0.0};
  std::array<glm::dvec3, 3> axes{glm::dvec3(1, 0, 0), glm::dvec3(0, 1, 0), glm::dvec3(0, 0, 1)};
};

// The axes for `kind` at a model turned by `rotation` ([rx, ry, rz] degrees,
// applied x, then y, then z). Rotate: the ring of rz turns about world z, that
// of ry about Rz.y and that of rx about Rz.Ry.x, so a ring's swept angle is
// exactly the change of its one angle.
std::array<glm::dvec3, 3> handle_axes(handle_kind kind, const glm::dvec3& rotation);

// Ids of handles and light markers in a frame's id buffer, apart from
// models' (index + 1), sprites' (bit 31) and avatars' (bit 30).
inline constexpr std::uint32_t handle_id_bit = 0x20000000u;
inline constexpr std::uint32_t light_id_bit = 0x10000000u;
std::uint32_t handle_id(handle_kind kind, handle_axis axis);
// The kind and axis of a handle id; none for any other id.
std::optional<std::pair<handle_kind, handle_axis>> handle_of(std::uint32_t id);

// How long an axis arrow is in world units at `centre`: a constant share of
// the view's height, whatever the distance.
double handle_length(const camera& cam, double fov_deg, const glm::dvec3& centre);

// A light as an editor's frame marks it: a disc facing the camera in its colour.
struct light_marker {
  glm::dvec3 position{0.0};
  std::uint8_t r = 255, g = 255, b = 255;
  std::uint32_t id = 0;
};

// Draws over a finished frame (colour and its id buffer, as render_frame
// wrote them), on top of the scene: the markers, then the handles. Pixels they
// cover take their colour and id, so picking finds them. Does nothing when
// `ids` does not match the frame's size.
void draw_light_markers(image& frame, std::span<std::uint32_t> ids, const camera& cam, double fov_deg,
                        std::span<const light_marker> lights);
void draw_handles(image& frame, std::span<std::uint32_t> ids, const camera& cam, double fov_deg,
                  const handle_set& handles);

}  // namespace roomcast::render
