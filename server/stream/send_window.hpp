#pragma once

#include <chrono>
#include <cstdint>
#include <deque>
#include <optional>

namespace roomcast::server {

// How many frames a client may have un-acknowledged: as many as the link's
// bandwidth-delay product holds, measured from its acks, so the frame rate is
// not capped by the round trip and no queue builds up in front of it.
//
// Each ack gives an RTT sample (send to ack of that frame) and a delivery
// rate sample (bytes acked since the frame was sent, over that time, as BBR
// measures it). The window is the minimum RTT times the recent highest rate,
// in frames of the recent mean size, plus one, within 1..max_frames. What a
// client says in its acks can only move the window inside those bounds: it
// keeps a record per frame in flight, at most max_frames of them.
class send_window {
 public:
  using clock = std::chrono::steady_clock;

  // `initial` frames until the first ack has measured the link.
  send_window(std::uint32_t initial, std::uint32_t max_frames);

  // Frame `frame` (numbered from 1, one more each time) of `bytes` went out.
  void sent(std::uint32_t frame, std::size_t bytes, clock::time_point now);
  // The client acked every frame up to `frame`, having held the newest of
  // them `held` since it came (decoding it): the samples are taken at when
  // it came, so a client slow to decode is not taken for a slow link; the
  // frames stay in flight until the ack. Frames not in flight are ignored.
  void acked(std::uint32_t frame, clock::time_point now, clock::duration held = {});
  // Whether an ack of `frame` would ack a frame in flight (else it changes nothing).
  bool covers(std::uint32_t frame) const;
  // When the oldest frame in flight has waited for its ack past the timeout
  // (a second, or four smoothed RTTs if longer), the client is taken to have
  // stopped acking: the window falls to one frame and the rate is measured
  // afresh from frames sent after, as TCP restarts after a retransmit timeout.
  void check_stall(clock::time_point now);

  std::uint32_t in_flight() const { return std::uint32_t(flight_.size()); }
  std::uint32_t frames() const { return window_; }
  bool full() const { return in_flight() >= window_; }

  // The estimates, zero before the first ack.
  double min_rtt_seconds() const { return min_rtt_; }
  double smoothed_rtt_seconds() const { return srtt_; }
  // The least RTT of the acks of the last quarter to half second: a queue in
  // front of the client raises every sample, while the client's own delay in
  // acking (its decoder, its page's other work) raises only some.
  double recent_min_rtt_seconds() const;
  double delivery_rate_bytes_per_second() const { return max_rate_; }
  // The highest rate of one ack's frames over their round trip in the last
  // ten seconds: a lower bound of what the link carries a frame at, even
  // while the stream sends less than it could (the delivery rate then only
  // says what was sent).
  double burst_rate_bytes_per_second() const { return burst_rate_; }
  // Whether the client, not the link, set the pace of the acks since the
  // last call: it held the frames (decoding, or waiting to) at least as long
  // as the link took to bring them. Frames that waited for the window then
  // waited for the client, and say nothing of the link (BBR's app-limited
  // samples, seen from the other end).
  bool take_client_paced();

 private:
  struct record {
    std::uint32_t frame;
    std::size_t bytes;
    clock::time_point sent_at;
    std::uint64_t delivered_at_send;  // bytes acked in all when this one went out
    clock::time_point delivered_time_at_send;
  };
  void update_window();
  // The RTT and rate samples of an ack of `bytes` ending with `r` (not after a stall).
  void sample(const record& r, std::size_t bytes, clock::time_point now);

  std::uint32_t max_frames_;
  std::uint32_t window_;
  std::deque<record> flight_;
  std::uint32_t last_sent_ = 0;
  std::uint32_t stalled_upto_ = 0;  // frames sent before a stall give no samples
  std::uint64_t delivered_ = 0;
  clock::time_point delivered_time_{};
  double min_rtt_ = 0, srtt_ = 0;
  clock::time_point min_rtt_at_{};
  double recent_min_ = 0, last_recent_min_ = 0;  // this quarter second's and the last's
  clock::time_point recent_at_{};
  double max_rate_ = 0, rate_in_round_ = 0;
  double burst_rate_ = 0;
  clock::time_point burst_at_{};
  clock::time_point rate_round_at_{};
  double mean_frame_bytes_ = 0;
  // Since the last take_client_paced: the time the acked frames were held by
  // the client and the time they took on the link.
  clock::duration held_sum_{}, link_sum_{};
};

}  // namespace roomcast::server
