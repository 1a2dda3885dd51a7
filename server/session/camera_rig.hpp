#pragma once

#include <bitset>
#include <chrono>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "collision/collision_world.hpp"
#include "collision/walker.hpp"
#include "level/level.hpp"
#include "renderer/scene.hpp"

namespace roomcast::server {

// The keys of docs/protocol.md "Camera and input" that move or turn the camera.
enum class move_key : unsigned {
  forward,
  back,
  left,
  right,
  up,
  down,
  look_up,
  look_down,
  turn_left,
  turn_right,
  run,
  count_,
};
using key_set = std::bitset<unsigned(move_key::count_)>;

// The key a KeyboardEvent.code stands for; codes that move nothing give none.
std::optional<move_key> key_from_code(std::string_view code);

inline constexpr double walk_speed = 3.0;   // m/s, also up and down
inline constexpr double run_factor = 2.0;   // while a Shift key is held
inline constexpr double turn_speed = 90.0;  // degrees/s, the look keys
// Held keys are released when no key or keys message came for this long: the
// client refreshes the set every 250 ms, so a lost key-up cannot keep a camera flying.
inline constexpr std::chrono::milliseconds held_keys_timeout{1000};

// Walking: the eye is this high over the feet of the capsule (radius 0.25 m,
// height 1.8 m) that collides with the level (docs/protocol.md "Walking and flying").
inline constexpr double eye_height = 1.7;

// Walking, the default, collides, falls and climbs; flying is the free camera.
enum class move_mode { walk, fly };
const char* to_string(move_mode m);
std::optional<move_mode> parse_move_mode(std::string_view s);

// Pitch clamped to [-89, 89], yaw wrapped into [-180, 180).
level::camera_doc normalized(level::camera_doc cam);

// The camera after `held` keys were held for `dt` seconds. Exact (turning
// while walking follows the arc), so integrating in one step or in many gives
// the same camera. Walking keys move in the horizontal plane along yaw.
level::camera_doc integrate_camera(level::camera_doc cam, key_set held, double dt);

// True when holding `held` changes the camera (a Shift key alone does not).
bool moves(key_set held);

render::camera to_render_camera(const level::camera_doc& cam);

// One client's camera and held keys, integrated over real time: the camera is
// advanced by the elapsed time whenever it is read. Flying, or without a
// collision world, it moves freely (integrate_camera); walking, the camera is
// the eye of a walker (collision/walker.hpp) stepped through the world.
// Lives on the client's strand.
class camera_rig {
 public:
  using clock = std::chrono::steady_clock;

  explicit camera_rig(level::camera_doc start = {}, clock::time_point now = clock::now());

  // Integrates up to `now`; returns whether the camera changed.
  bool advance(clock::time_point now);

  void key(std::string_view code, bool down, clock::time_point now);
  void keys(const std::vector<std::string>& down, clock::time_point now);
  void look(double dyaw, double dpitch);
  // Walking, the camera lands on the free spot nearest the target.
  void teleport(const std::optional<level::vec3>& position, std::optional<double> yaw,
                std::optional<double> pitch);

  // The session's collision world (it changes with the scene). With none the
  // camera moves freely.
  void attach(std::shared_ptr<const collision::world> world, clock::time_point now);
  // The scene changed under the camera: walking, out of anything now in its
  // way, and it looks again for the ground. Returns whether the camera moved.
  bool settle(clock::time_point now);
  // Turning fly off puts the camera on the nearest free spot.
  void set_mode(move_mode m, clock::time_point now);
  move_mode mode() const { return mode_; }

  const level::camera_doc& camera() const { return cam_; }
  // Whether the camera moves on by itself: keys are held, or a walker is in the air.
  bool moving() const { return moves(held_) || (walking() && !walker_.grounded); }

 private:
  bool walking() const { return mode_ == move_mode::walk && world_ != nullptr; }
  // The walker's camera over `dt` seconds with `keys` held, in substeps.
  void walk(key_set keys, double dt);
  // Walking: the camera's place made free (nearest free spot) and the walker put there.
  void place_walker();

  level::camera_doc cam_;
  move_mode mode_ = move_mode::walk;
  std::shared_ptr<const collision::world> world_;
  collision::walker walker_;
  // The walker's spot was inside a closed solid when last placed or settled.
  bool shut_in_ = false;
  key_set held_;
  clock::time_point last_;      // the camera is integrated up to here
  clock::time_point last_key_;  // the last key or keys message
};

}  // namespace roomcast::server
