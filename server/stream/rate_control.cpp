#include "server/stream/rate_control.hpp"

#include <algorithm>

namespace roomcast::server {
namespace {

// One step at most this often, so a burst of acks counts once.
constexpr std::chrono::milliseconds step{200};
// After a back-off the link is left alone this long before probing up.
constexpr std::chrono::milliseconds hold{1000};
// A queue: the smoothed RTT this much over the minimum (and 10 ms more).
constexpr double queue_factor = 1.5;
constexpr double queue_slack_seconds = 0.010;
// Frames wait for the window and the acks deliver less than this share of
// the bitrate: the link carries less than the stream is encoded for.
constexpr double short_share = 0.9;
constexpr std::chrono::seconds startup{2};
// Back off to this share of the delivery rate, or by this factor.
constexpr double backoff_share = 0.85, backoff_factor = 0.8;
// Probe up by this factor a step: about x1.5 a second, so the floor comes
// back to 4 Mbit/s in well under ten seconds.
constexpr double probe_factor = 1.08;
// Under the floor the stream is a small share of the link it had: probing
// faster brings the frame rate (and size) back in seconds, not tens of them.
constexpr double under_floor_probe_factor = 1.2;
// Below the floor bitrate the frame rate falls, to this share at most (7.5
// fps of 60): a picture or so a second less than that is no stream.
constexpr double min_frame_share = 0.125;
// Half size under half the floor, full size again from three quarters of it,
// and a change of size at most this often.
constexpr double half_below = 0.5, full_from = 0.75;
constexpr std::chrono::seconds resize_hold{3};

}  // namespace

rate_control::rate_control(int max_kbps, int min_kbps)
    : max_kbps_(std::max(max_kbps, min_kbps)), min_kbps_(min_kbps), kbps_(max_kbps_) {}

void rate_control::set_max(int kbps) {
  max_kbps_ = std::max(double(kbps), min_kbps_);
  kbps_ = std::min(kbps_, max_kbps_);
}

void rate_control::update(double rtt, double min_rtt, double delivery_bytes_per_second, clock::time_point now,
                          bool window_limited) {
  if (min_rtt <= 0 || now - last_step_ < step) return;
  if (first_step_ == clock::time_point{}) first_step_ = now;
  last_step_ = now;
  const double delivered_kbps = delivery_bytes_per_second * 8 / 1000;
  const bool queueing = rtt > min_rtt * queue_factor + queue_slack_seconds;
  // Not while the window is still growing to the link at the start.
  const bool short_of_link =
      window_limited && delivered_kbps < kbps_ * short_share && now - first_step_ >= startup;
  if (queueing || short_of_link) {
    // Under the floor (the frame rate falls) only while frames wait for the
    // window; a queue alone backs off to the floor, or holds below it.
    const double lowest = window_limited ? min_kbps_ * min_frame_share : std::min(min_kbps_, kbps_);
    kbps_ = std::min(kbps_ * backoff_factor, std::max(delivered_kbps * backoff_share, lowest));
    kbps_ = std::max(kbps_, lowest);
    last_backoff_ = now;
  } else if (now - last_backoff_ >= hold) {
    kbps_ = kbps_ < min_kbps_ ? std::min(min_kbps_, kbps_ * under_floor_probe_factor) : kbps_ * probe_factor;
  }
  kbps_ = std::clamp(kbps_, min_kbps_ * min_frame_share, max_kbps_);
  pick_size(now);
}

void rate_control::pick_size(clock::time_point now) {
  const bool want = half_allowed_ && kbps_ < min_kbps_ * (half_ ? full_from : half_below);
  if (want == half_ || (last_resize_ != clock::time_point{} && now - last_resize_ < resize_hold)) return;
  half_ = want;
  last_resize_ = now;
}

void rate_control::allow_half_size(bool allowed) {
  half_allowed_ = allowed;
  if (!allowed) half_ = false;
}

double rate_control::size_floor_kbps() const {
  // At half size a quarter of the pixels: half the floor is still twice the
  // bits a pixel of the full size gets at the floor.
  return half_ ? min_kbps_ * half_below : min_kbps_;
}

int rate_control::bitrate_kbps() const {
  return int(std::max(kbps_, size_floor_kbps()));
}

double rate_control::frame_rate_share() const {
  return std::min(1.0, kbps_ / size_floor_kbps());
}

}  // namespace roomcast::server
