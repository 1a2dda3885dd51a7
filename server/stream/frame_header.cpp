#include "server/stream/frame_header.hpp"

#include <bit>
#include <cassert>

namespace roomcast::server {
namespace {

// Byte 17, the flags.
constexpr std::uint8_t keyframe_flag = 1;

void put_u16(std::uint8_t* p, std::uint16_t v) {
  p[0] = std::uint8_t(v);
  p[1] = std::uint8_t(v >> 8);
}
void put_u32(std::uint8_t* p, std::uint32_t v) {
  for (int i = 0; i < 4; ++i) p[i] = std::uint8_t(v >> (8 * i));
}
void put_f32(std::uint8_t* p, float v) {
  put_u32(p, std::bit_cast<std::uint32_t>(v));
}
std::uint16_t get_u16(const std::uint8_t* p) {
  return std::uint16_t(p[0] | (p[1] << 8));
}
std::uint32_t get_u32(const std::uint8_t* p) {
  return std::uint32_t(p[0]) | (std::uint32_t(p[1]) << 8) | (std::uint32_t(p[2]) << 16) |
         (std::uint32_t(p[3]) << 24);
}
float get_f32(const std::uint8_t* p) {
  return std::bit_cast<float>(get_u32(p));
}

}  // namespace

std::size_t header_bytes(const frame_header& h) {
  return h.camera ? frame_header_camera_size : frame_header_size;
}

void write_frame_header(const frame_header& h, std::span<std::uint8_t> out) {
  assert(out.size() >= header_bytes(h));
  std::uint8_t* p = out.data();
  p[0] = 'R';
  p[1] = 'C';
  p[2] = 'F';
  p[3] = '1';
  put_u32(p + 4, h.frame);
  put_u32(p + 8, h.seq);
  put_u16(p + 12, h.width);
  put_u16(p + 14, h.height);
  p[16] = std::uint8_t(h.format);
  p[17] = h.keyframe ? keyframe_flag : 0;
  // Bytes 18..19: the header's size, 0 in version 1 (whose readers take them as reserved).
  put_u16(p + 18, h.camera ? std::uint16_t(frame_header_camera_size) : 0);
  put_u32(p + 20, h.render_us);
  put_u32(p + 24, h.encode_us);
  if (!h.camera) return;
  const frame_camera& c = *h.camera;
  put_f32(p + 28, c.position.x);
  put_f32(p + 32, c.position.y);
  put_f32(p + 36, c.position.z);
  put_f32(p + 40, c.yaw);
  put_f32(p + 44, c.pitch);
  put_f32(p + 48, c.fov);
}

void set_frame_number(std::span<std::uint8_t> message, std::uint32_t frame) {
  assert(message.size() >= frame_header_size);
  put_u32(message.data() + 4, frame);
}

std::optional<frame_header> read_frame_header(std::span<const std::uint8_t> bytes) {
  if (bytes.size() < frame_header_size) return std::nullopt;
  const std::uint8_t* p = bytes.data();
  if (p[0] != 'R' || p[1] != 'C' || p[2] != 'F' || p[3] != '1') return std::nullopt;
  if (p[16] < 1 || p[16] > 3) return std::nullopt;
  if ((p[17] & ~keyframe_flag) != 0) return std::nullopt;
  const std::uint16_t size = get_u16(p + 18);
  if (size != 0 && size != frame_header_camera_size) return std::nullopt;
  if (size > bytes.size()) return std::nullopt;
  frame_header h;
  h.frame = get_u32(p + 4);
  h.seq = get_u32(p + 8);
  h.width = get_u16(p + 12);
  h.height = get_u16(p + 14);
  h.format = frame_format(p[16]);
  h.keyframe = (p[17] & keyframe_flag) != 0;
  h.render_us = get_u32(p + 20);
  h.encode_us = get_u32(p + 24);
  if (size == frame_header_camera_size) {
    h.camera = frame_camera{{get_f32(p + 28), get_f32(p + 32), get_f32(p + 36)},
                            get_f32(p + 40),
                            get_f32(p + 44),
                            get_f32(p + 48)};
  }
  return h;
}

}  // namespace roomcast::server
