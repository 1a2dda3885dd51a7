#pragma once

#include <cstddef>
#include <cstdint>
#include <optional>
#include <span>

#include <glm/vec3.hpp>

#include "server/stream/view_settings.hpp"

namespace roomcast::server {

// The header of one binary frame message (docs/protocol.md "Frames"),
// little-endian, followed by the complete JPEG or PNG file or one frame of
// the client's H.264 stream. Version 1 is 28 bytes; version 2, for a client
// whose hello asked for it, adds the camera the frame was rendered from and
// says its own size, so a page can re-project the picture while it turns.
inline constexpr std::size_t frame_header_size = 28;
inline constexpr std::size_t frame_header_camera_size = 52;

// The camera of a version-2 header: docs/protocol.md's position, yaw and
// pitch (degrees) and the scene's vertical field of view.
struct frame_camera {
  glm::vec3 position{0.0f};
  float yaw = 0.0f, pitch = 0.0f, fov = 60.0f;
  bool operator==(const frame_camera&) const = default;
};

struct frame_header {
  std::uint32_t frame = 0;  // from 1, per client
  std::uint32_t seq = 0;    // of the last input message applied before rendering
  std::uint16_t width = 0, height = 0;
  frame_format format = frame_format::jpeg;
  std::uint32_t render_us = 0, encode_us = 0;
  bool keyframe = false;               // an H.264 frame that decodes without the ones before
  std::optional<frame_camera> camera;  // version 2 only
  bool operator==(const frame_header&) const = default;
};

// frame_header_size, or frame_header_camera_size with a camera: where the image starts.
std::size_t header_bytes(const frame_header& h);

// Writes header_bytes(h) bytes; `out` must hold at least that many.
void write_frame_header(const frame_header& h, std::span<std::uint8_t> out);

// The frame number is given when the frame is sent, not when it is rendered:
// a frame that a newer one replaces takes no number. `message` starts with a header.
void set_frame_number(std::span<std::uint8_t> message, std::uint32_t frame);

// None unless the bytes start with "RCF1", a known format, known flags and a
// header size of a known version (0 for version 1, 52 for version 2) that
// the bytes hold.
std::optional<frame_header> read_frame_header(std::span<const std::uint8_t> bytes);

}  // namespace roomcast::server
