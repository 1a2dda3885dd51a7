#pragma once

// What the load tools check and count of the frames they get: each binary message
// is read with the server's own frame header (protocol v1, "Frames") and held
// against the frame before it and what the client asked.

#include <cstddef>
#include <cstdint>
#include <functional>
#include <optional>
#include <span>
#include <string>

#include "server/stream/frame_header.hpp"

namespace roomcast::bench {

// Checks each frame of one connection: a valid RCF1 header, frame numbers from 1
// and increasing, input seq not going back nor ahead of the last sent, the view's
// size and format, a complete JPEG or a PNG signature. Each problem goes to `note`.
class frame_checker {
 public:
  // `format` is the view's: "jpeg", "png", "h264", or "auto" (H.264 or JPEG,
  // the server's pick; the first H.264 frame after JPEG a keyframe). The header of `message`, or nothing
  // when it has none the server could have written.
  std::optional<server::frame_header> check(std::span<const std::uint8_t> message,
                                            std::uint32_t last_sent_seq, int width, int height,
                                            const std::string& format,
                                            const std::function<void(std::string)>& note);

 private:
  std::uint64_t checked_ = 0;
  std::uint32_t last_seq_ = 0;
  std::uint32_t last_frame_ = 0;
  std::optional<server::frame_format> last_format_;
};

// Frames counted over a stretch of time, and what their headers say of them.
struct frame_totals {
  std::uint64_t frames = 0;
  std::uint64_t bytes = 0;  // the whole messages, headers included
  std::uint64_t render_us = 0;
  std::uint64_t encode_us = 0;
  std::uint64_t h264_frames = 0;

  void add(const server::frame_header& h, std::size_t message_size);
  frame_totals& operator+=(const frame_totals& other);
  // Means per frame; 0 without frames.
  double render_ms() const;
  double encode_ms() const;
  double kib_per_frame() const;
};

}  // namespace roomcast::bench
