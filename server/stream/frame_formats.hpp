#pragma once

#include <cstdint>
#include <span>
#include <string_view>
#include <vector>

#include "codecs/image_encoders.hpp"
#include "common/result.hpp"
#include "renderer/image.hpp"
#include "server/stream/video_stream.hpp"
#include "server/stream/view_settings.hpp"

namespace roomcast::server {

// What encoding one rendered picture needs: the picture, the view it was
// rendered for, the render thread's JPEG encoder, and for a stream the
// client's encoder state with this frame's keyframe and bitrate.
struct frame_encoding {
  const render::image& picture;
  const view_settings& view;
  render::jpeg_encoder& jpeg;
  video_stream* video = nullptr;
  bool keyframe = false;
  int bitrate_kbps = 0;
};

// One frame format the server sends: its name in `view.format` and the
// `stream` message, whether it is a stream (each frame refers to the one
// before, so an encoded frame is never replaced or dropped), and how a
// picture becomes its bytes (true: a keyframe). A new format is one codec in
// codecs/ and one entry in frame_formats.cpp.
struct frame_format_spec {
  frame_format format;
  std::string_view name;
  bool video;
  result<bool> (*encode)(const frame_encoding& in, std::vector<std::uint8_t>& out);
};

// Every format, in the order the protocol's messages name them.
std::span<const frame_format_spec> frame_formats();
const frame_format_spec& spec_of(frame_format format);
// The format named `name` on the wire, or null.
const frame_format_spec* find_frame_format(std::string_view name);

}  // namespace roomcast::server
