#include "server/stream/format_pick.hpp"

#include <cmath>

namespace roomcast::server {
namespace {

// A round trip under this is a near link (loopback, a LAN); over the second,
// a remote one. The gap between them is hysteresis too.
constexpr double near_rtt_seconds = 0.005, remote_rtt_seconds = 0.010;
// While video is sent its small frames cannot show whether the link would
// carry JPEG, so a near link is given a try; JPEG's own frames then must
// cross at three quarters of what JPEG needs at least, or video comes back
// and JPEG is not tried again for a while.
constexpr double jpeg_short = 0.75;
constexpr std::chrono::seconds retry_jpeg_after{30};
// How long a reason must hold: to JPEG slowly (it costs the link eight
// times the bytes), back to video quickly (frames queue meanwhile).
constexpr std::chrono::seconds to_jpeg_hold{3};
constexpr std::chrono::seconds to_video_hold{1};

std::string ms(double seconds) {
  return std::to_string(int(std::lround(seconds * 1000))) + " ms";
}

}  // namespace

format_pick::format_pick() : why_("video until the link is measured") {}

// Video: whether JPEG would do better now, and why_ says why not. JPEG:
// whether the link has stopped carrying it.
bool format_pick::wants_switch(const format_inputs& in, clock::time_point now) {
  const std::string rtt = "RTT " + ms(in.min_rtt_seconds);
  if (format_ == frame_format::jpeg) {
    if (in.min_rtt_seconds > remote_rtt_seconds) return say("video: remote link (" + rtt + ")", true);
    if (in.burst_bytes_per_second < jpeg_short * in.jpeg_bytes_per_second)
      return say("video: the link cannot carry JPEG at the frame rate", true);
    return say("JPEG: near fast link (" + rtt + "), render workers were busy", false);
  }
  if (in.min_rtt_seconds >= near_rtt_seconds) return say("video: remote link (" + rtt + ")", false);
  if (no_jpeg_until_ && now < *no_jpeg_until_)
    return say("video: the link could not carry JPEG at the frame rate", false);
  if (in.render_seconds <= in.frame_period_seconds)
    return say("video: near link, render workers keep up", false);
  return say("JPEG: near link (" + rtt + "), render workers busy (" + ms(in.render_seconds) + " a frame)",
             true);
}

frame_format format_pick::update(const format_inputs& in, clock::time_point now) {
  if (in.min_rtt_seconds <= 0) return format_;
  if (!wants_switch(in, now)) {
    // The wait starts again when the reason to switch comes back.
    switching_since_.reset();
    return format_;
  }
  if (!switching_since_) switching_since_ = now;
  const auto hold = format_ == frame_format::h264 ? to_jpeg_hold : to_video_hold;
  if (now - *switching_since_ < hold) {
    if (format_ == frame_format::h264) why_ = "video, soon " + why_;
    return format_;
  }
  format_ = format_ == frame_format::h264 ? frame_format::jpeg : frame_format::h264;
  switching_since_.reset();
  // Back from JPEG: the link did not carry it (or is remote now); not again soon.
  if (format_ == frame_format::h264) no_jpeg_until_ = now + retry_jpeg_after;
  return format_;
}

double jpeg_bytes_per_second(int width, int height, double fps) {
  return 45000.0 * double(width) * double(height) / (1280.0 * 720.0) * fps;
}

}  // namespace roomcast::server
