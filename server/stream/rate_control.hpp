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
//
// Below the floor bitrate the frame rate steps down instead: when frames
// still wait for the window at the floor while the acks deliver less than the
// stream sends or a queue builds, the rate the stream is held to goes on falling, to an eighth
// of the floor at most, as a share of the view's frame rate at the floor's
// bitrate (each frame keeps the floor's bits, so the picture stays as sharp).
// Only the window says so: a still scene's few small frames deliver little
// too, but none of them waits. Probing up raises the frame rate first.
//
// Where the view allows it (allow_half_size), once the frame rate would fall
// under half the view's, the picture halves in width and height instead: a
// quarter of the pixels at half the floor's bitrate (twice its bits per
// pixel), at up to the view's full frame rate again, with the frame rate
// falling below that half floor. It comes back to full size once the rate
// rises to three quarters of the floor; each change of size costs a keyframe,
// so changes are at least a few seconds apart.
class rate_control {
 public:
  using clock = std::chrono::steady_clock;

  rate_control(int max_kbps, int min_kbps = 300);

  // The most the stream needs (from its view size); the bitrate stays under it.
  void set_max(int kbps);
  // After an ack: the window's recent and all-time minimum RTT (a queue
  // raises the recent one: the least of the last acks, so that a client slow
  // to ack some frames is not taken for a queue) and delivery rate, and
  // whether frames waited for the window since the last update (then the
  // link, not the picture, sets the delivery rate).
  void update(double rtt, double min_rtt, double delivery_bytes_per_second, clock::time_point now,
              bool window_limited = false);

  // What the encoder is given: never under the floor.
  int bitrate_kbps() const;
  // The share of the view's frame rate to render at: 1 down to 1/8, under 1
  // only while the link carries less than the floor bitrate.
  double frame_rate_share() const;

  // Whether the view is large enough to be rendered at half its size.
  void allow_half_size(bool allowed);
  // Whether frames are rendered at half the view's width and height now.
  bool half_size() const { return half_; }

 private:
  // The rate the stream is held to: the bitrate at full frame rate, or under
  // the floor the floor's bitrate at a share of the frame rate.
  double max_kbps_, min_kbps_, kbps_;
  bool half_allowed_ = false, half_ = false;
  clock::time_point first_step_{}, last_step_{}, last_backoff_{}, last_resize_{};

  void pick_size(clock::time_point now);
  // The floor for the size frames are rendered at: under it the frame rate falls.
  double size_floor_kbps() const;
};

}  // namespace roomcast::server
