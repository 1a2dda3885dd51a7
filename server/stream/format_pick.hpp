#pragma once

#include <chrono>
#include <optional>
#include <string>

#include "server/stream/view_settings.hpp"

namespace roomcast::server {

// What the server knows of one client's link and of its own load when it
// picks the client's frame format.
struct format_inputs {
  double min_rtt_seconds = 0;  // 0: not measured yet
  // The link's rate as a frame crosses it alone (bytes of an ack over its
  // round trip): a lower bound of what it could carry, since the stream
  // itself sends less than that.
  double burst_bytes_per_second = 0;
  // What JPEG at the view's size and max_fps would need.
  double jpeg_bytes_per_second = 0;
  // A frame's smoothed time from the request to the render workers to its
  // encoded bytes, and the view's frame period: the first over the second
  // means the workers are the bottleneck (frames are skipped for CPU).
  double render_seconds = 0;
  double frame_period_seconds = 0;
};

// Picks H.264 or JPEG for a client that decodes both. Video costs the server
// about 4 ms more CPU per 720p frame than JPEG and an eighth of the bytes, so:
// video while the link could not carry JPEG at the frame rate (its round
// trip says it is remote, or JPEG was tried and its frames crossed too
// slowly); JPEG when the link is near (loopback-like) and the render workers
// are the bottleneck, kept while its frames cross fast enough. Each switch
// waits for its reason to hold a while (hysteresis), so a passing figure does
// not flip the stream.
class format_pick {
 public:
  using clock = std::chrono::steady_clock;

  format_pick();

  // The format to send now, from the latest figures.
  frame_format update(const format_inputs& in, clock::time_point now);

  frame_format format() const { return format_; }
  // In words, why the format is what it is (the overlay shows it).
  const std::string& why() const { return why_; }

 private:
  // Whether the figures call for the other format; sets why_ either way.
  bool wants_switch(const format_inputs& in, clock::time_point now);
  bool say(std::string why, bool switch_now) {
    why_ = std::move(why);
    return switch_now;
  }

  frame_format format_ = frame_format::h264;
  std::string why_;
  std::optional<clock::time_point> switching_since_;  // the reason to switch has held since
  std::optional<clock::time_point> no_jpeg_until_;    // after JPEG was tried and left
};

// What JPEG (quality 75) needs at a view size and frame rate: about 45 kB a
// frame at 1280x720 on the textured default level, in proportion to the pixels.
double jpeg_bytes_per_second(int width, int height, double fps);

}  // namespace roomcast::server
