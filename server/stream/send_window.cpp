#include "server/stream/send_window.hpp"

#include <algorithm>
#include <cmath>

namespace roomcast::server {
namespace {

// The minimum RTT is forgotten after this long, so a route that got slower
// is seen; the highest delivery rate is the best of the last two periods of
// this length, so one slow ack does not shrink the window and a link that
// got slower is seen within a few seconds.
constexpr std::chrono::seconds min_rtt_expiry{10};
// The recent minimum RTT is kept in buckets of this long, the last two.
constexpr std::chrono::milliseconds recent_bucket{250};
constexpr std::chrono::milliseconds rate_round{1000};
// No ack for this long (or four smoothed RTTs if longer): the client stalled.
constexpr std::chrono::milliseconds min_ack_timeout{1000};

double seconds(send_window::clock::duration d) {
  return std::chrono::duration<double>(d).count();
}

}  // namespace

send_window::send_window(std::uint32_t initial, std::uint32_t max_frames)
    : max_frames_(std::max<std::uint32_t>(1, max_frames)),
      window_(std::clamp<std::uint32_t>(initial, 1, max_frames_)) {}

void send_window::sent(std::uint32_t frame, std::size_t bytes, clock::time_point now) {
  if (delivered_time_ == clock::time_point{}) delivered_time_ = now;
  // Only frames the window allowed are recorded: no more than max_frames.
  if (flight_.size() >= max_frames_) flight_.pop_front();
  flight_.push_back({frame, bytes, now, delivered_, delivered_time_});
  last_sent_ = frame;
  const double b = double(bytes);
  mean_frame_bytes_ = mean_frame_bytes_ == 0 ? b : mean_frame_bytes_ + (b - mean_frame_bytes_) / 8;
}

void send_window::acked(std::uint32_t frame, clock::time_point now, clock::duration held) {
  if (!covers(frame)) return;
  std::optional<record> last;
  std::size_t bytes = 0;
  while (!flight_.empty() && flight_.front().frame <= frame) {
    bytes += flight_.front().bytes;
    delivered_ += flight_.front().bytes;
    last = flight_.front();
    flight_.pop_front();
  }
  // When the newest frame came: no earlier than it went, nor than the last ack's.
  const auto came = std::max({now - std::max(held, clock::duration{}), last->sent_at, delivered_time_});
  delivered_time_ = came;
  held_sum_ += now - came;
  link_sum_ += came - last->sent_at;
  // An ack that ends a stall says how long the client slept, not the link.
  if (last->frame <= stalled_upto_ || now < last->sent_at) return;
  sample(*last, bytes, came);
  update_window();
}

bool send_window::take_client_paced() {
  const bool paced = held_sum_ > clock::duration{} && held_sum_ >= link_sum_;
  held_sum_ = link_sum_ = {};
  return paced;
}

double send_window::recent_min_rtt_seconds() const {
  return last_recent_min_ > 0 ? std::min(last_recent_min_, recent_min_) : recent_min_;
}

bool send_window::covers(std::uint32_t frame) const {
  return !flight_.empty() && frame >= flight_.front().frame && frame <= last_sent_;
}

void send_window::check_stall(clock::time_point now) {
  if (flight_.empty() || flight_.back().frame <= stalled_upto_) return;
  const auto timeout = std::max<clock::duration>(
      min_ack_timeout, std::chrono::duration_cast<clock::duration>(std::chrono::duration<double>(4 * srtt_)));
  if (now - flight_.front().sent_at < timeout) return;
  stalled_upto_ = flight_.back().frame;
  window_ = 1;
  max_rate_ = rate_in_round_ = burst_rate_ = 0;
}

void send_window::sample(const record& r, std::size_t bytes, clock::time_point now) {
  const double rtt = std::max(1e-4, seconds(now - r.sent_at));
  srtt_ = srtt_ == 0 ? rtt : srtt_ + (rtt - srtt_) / 8;
  if (min_rtt_ == 0 || rtt <= min_rtt_ || now - min_rtt_at_ > min_rtt_expiry) {
    min_rtt_ = rtt;
    min_rtt_at_ = now;
  }
  if (recent_min_ == 0 || now - recent_at_ >= recent_bucket) {
    last_recent_min_ = recent_min_;
    recent_min_ = rtt;
    recent_at_ = now;
  } else {
    recent_min_ = std::min(recent_min_, rtt);
  }
  const double interval = std::max(rtt, seconds(now - r.delivered_time_at_send));
  const double rate = double(delivered_ - r.delivered_at_send) / interval;
  if (now - rate_round_at_ > rate_round) {
    // A new round: the best of this one and the last.
    max_rate_ = std::max(rate_in_round_, rate);
    rate_in_round_ = rate;
    rate_round_at_ = now;
  } else {
    rate_in_round_ = std::max(rate_in_round_, rate);
    max_rate_ = std::max(max_rate_, rate);
  }
  // Kept as long as the minimum RTT: large frames (keyframes) give the
  // telling samples, and they are few.
  const double burst = double(bytes) / rtt;
  if (burst >= burst_rate_ || now - burst_at_ > min_rtt_expiry) {
    burst_rate_ = burst;
    burst_at_ = now;
  }
}

void send_window::update_window() {
  if (mean_frame_bytes_ <= 0 || min_rtt_ <= 0) return;
  const double bdp_frames = max_rate_ * min_rtt_ / mean_frame_bytes_;
  const double frames = std::ceil(bdp_frames) + 1;
  window_ = std::uint32_t(std::clamp(frames, 1.0, double(max_frames_)));
}

}  // namespace roomcast::server
