#pragma once

#include <chrono>

namespace roomcast::server {

// Whether a video view is rendered at half its width and height because the
// server, not the link, holds its frames back: when a frame takes longer
// from its start to its image (the render pool's queue included) than
// slow_periods of the view's frame period, smoothed, the stream would lose
// frames to the CPU; a quarter of the pixels costs about half the
// render and a quarter of the encode, so the frames keep coming instead
// (docs/performance.md "Crowds: half size under load"). Full size comes
// back once half-size frames take under fast_periods of the period, where a
// full one would fit again. Each change of size costs a keyframe, so changes
// are at least `hold` apart, and a return to full size that proved too slow
// doubles the hold before the next (up to max_hold).
class render_load {
 public:
  using clock = std::chrono::steady_clock;

  static constexpr double slow_periods = 1.5;
  static constexpr double fast_periods = 0.4;
  static constexpr clock::duration first_hold = std::chrono::seconds(2);
  static constexpr clock::duration max_hold = std::chrono::seconds(16);

  // A frame took `seconds` from its start to its image, at half size or not,
  // in a stream whose frames are `period_seconds` apart.
  void rendered(double seconds, bool at_half, double period_seconds, clock::time_point now);
  bool half_size() const { return half_; }

 private:
  double full_seconds_ = 0, half_seconds_ = 0;  // smoothed, per size; 0: no frame yet
  bool half_ = false;
  clock::time_point since_{};      // the first frame, or the last change of size
  clock::time_point last_full_{};  // the last return to full size
  clock::duration hold_ = first_hold;
};

}  // namespace roomcast::server
