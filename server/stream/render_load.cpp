#include "server/stream/render_load.hpp"

#include <algorithm>

namespace roomcast::server {

void render_load::rendered(double seconds, bool at_half, double period_seconds, clock::time_point now) {
  if (!(seconds >= 0) || !(period_seconds > 0)) return;
  if (since_ == clock::time_point{}) since_ = now;
  // Frames of the other size (started before a change) say nothing of this one.
  if (at_half != half_) return;
  double& smoothed = half_ ? half_seconds_ : full_seconds_;
  smoothed = smoothed == 0 ? seconds : smoothed + (seconds - smoothed) / 8;
  if (now - since_ < hold_) return;
  if (!half_ && smoothed > slow_periods * period_seconds) {
    // Too slow again soon after coming back: wait longer before the next try.
    const bool bounced = last_full_ != clock::time_point{} && now - last_full_ < 2 * hold_;
    hold_ = bounced ? std::min(2 * hold_, max_hold) : first_hold;
    half_ = true;
    half_seconds_ = 0;
  } else if (half_ && smoothed < fast_periods * period_seconds) {
    half_ = false;
    full_seconds_ = 0;
    last_full_ = now;
  } else {
    return;
  }
  since_ = now;
}

}  // namespace roomcast::server
