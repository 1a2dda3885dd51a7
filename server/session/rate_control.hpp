#pragma once

#include <chrono>

namespace roomcast::server {

// The video bitrate for one client, from what its send window measures: a
// round trip growing past the link's own (a queue building up), or frames
// waiting for the window while the acks deliver less than the bitrate (the
// window keeps the queue short, so the frame rate falls instead of the RTT
// growing), backs the bitrate off to below the delivery rate; a link that holds its round trip lets it probe
// upward again, up to the most the view size needs. Delay-based, since the window keeps few frames in flight
// and loss is never seen over TCP.
class rate_control {
 public:
  using clock = std::chrono::steady_clock;

  rate_control(int max_kbps, int min_kbps = 300);

  // The most the stream needs (from its view size); the bitrate stays under it.
  void set_max(int kbps);
  // After an ack: the window's smoothed and minimum RTT and delivery rate,
  // and whether frames waited for the window since the last update (then the
  // link, not the picture, sets the delivery rate).
  void update(double srtt, double min_rtt, double delivery_bytes_per_second, clock::time_point now,
              bool window_limited = false);

  int bitrate_kbps() const { return int(kbps_); }

 private:
  double max_kbps_, min_kbps_, kbps_;
  clock::time_point first_step_{}, last_step_{}, last_backoff_{};
};

}  // namespace roomcast::server
