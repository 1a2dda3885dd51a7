#pragma once

#include <cstddef>
#include <cstdint>
#include <optional>
#include <span>

#include "server/session/protocol.hpp"

namespace roomcast::server {

// The header of one binary frame message (docs/protocol.md "Frames"): 28 bytes,
// little-endian, followed by the complete JPEG or PNG file or one frame of
// the client's H.264 stream.
inline constexpr std::size_t frame_header_size = 28;

struct frame_header {
  std::uint32_t frame = 0;  // from 1, per client
  std::uint32_t seq = 0;    // of the last input message applied before rendering
  std::uint16_t width = 0, height = 0;
  frame_format format = frame_format::jpeg;
  std::uint32_t render_us = 0, encode_us = 0;
  bool keyframe = false;  // an H.264 frame that decodes without the ones before
  bool operator==(const frame_header&) const = default;
};

void write_frame_header(const frame_header& h, std::span<std::uint8_t, frame_header_size> out);

// The frame number is given when the frame is sent, not when it is rendered:
// a frame that a newer one replaces takes no number.
void set_frame_number(std::span<std::uint8_t, frame_header_size> header, std::uint32_t frame);

// None unless the bytes start with "RCF1", a known format, known flags and
// zero reserved bytes.
std::optional<frame_header> read_frame_header(std::span<const std::uint8_t> bytes);

}  // namespace roomcast::server
