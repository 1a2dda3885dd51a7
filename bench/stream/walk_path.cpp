#include "bench/stream/walk_path.hpp"

#include <algorithm>
#include <cmath>

namespace roomcast::bench {

render::camera walk_camera(const render::camera& start, int frame, double fps) {
  constexpr double walk_seconds = 3, turn_seconds = 2, speed = 1.4, turn_rate = 90;
  const double t = double(frame) / fps;
  const double walked = std::min(t, walk_seconds) * speed;
  const double turned = std::clamp(t - walk_seconds, 0.0, turn_seconds) * turn_rate;
  render::camera c = start;
  const double yaw = double(start.yaw) * M_PI / 180.0;
  c.position.x += float(-std::sin(yaw) * walked);
  c.position.z += float(-std::cos(yaw) * walked);
  c.yaw = float(double(start.yaw) + turned);
  return c;
}

}  // namespace roomcast::bench
