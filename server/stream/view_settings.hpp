#pragma once

#include <cstdint>

namespace roomcast::server {

// How a frame's picture is encoded: one image per frame (JPEG, PNG), or the
// next frame of the client's H.264 stream (docs/protocol.md "Video").
enum class frame_format : std::uint8_t { jpeg = 1, png = 2, h264 = 3 };

// What a client's frames look like ("view"); every client starts with these.
struct view_settings {
  int width = 1280;
  int height = 720;
  frame_format format = frame_format::jpeg;
  int quality = 75;
  int max_fps = 60;
  bool operator==(const view_settings&) const = default;
};

// Whether the view is the video stream, whose frames are never replaced or
// dropped once encoded (each refers to the one before).
// (frame_formats.cpp: the format's entry says.)
bool is_video(const view_settings& v);

}  // namespace roomcast::server
