#include "server/session/camera_rig.hpp"

#include <algorithm>
#include <cmath>
#include <numbers>
#include <utility>

namespace roomcast::server {
namespace {

constexpr std::pair<std::string_view, move_key> key_codes[] = {
    {"KeyW", move_key::forward},    {"KeyS", move_key::back},
    {"KeyA", move_key::left},       {"KeyD", move_key::right},
    {"Space", move_key::up},        {"KeyC", move_key::down},
    {"KeyI", move_key::look_up},    {"ArrowUp", move_key::look_up},
    {"KeyK", move_key::look_down},  {"ArrowDown", move_key::look_down},
    {"KeyJ", move_key::turn_left},  {"ArrowLeft", move_key::turn_left},
    {"KeyL", move_key::turn_right}, {"ArrowRight", move_key::turn_right},
    {"ShiftLeft", move_key::run},   {"ShiftRight", move_key::run},
};

bool held(key_set keys, move_key k) {
  return keys.test(unsigned(k));
}

// +1, -1 or 0 for a pair of opposite keys.
double axis(key_set keys, move_key plus, move_key minus) {
  return (held(keys, plus) ? 1.0 : 0.0) - (held(keys, minus) ? 1.0 : 0.0);
}

double radians(double deg) {
  return deg * std::numbers::pi / 180.0;
}

}  // namespace

const char* to_string(move_mode m) {
  return m == move_mode::fly ? "fly" : "walk";
}

std::optional<move_mode> parse_move_mode(std::string_view s) {
  if (s == "walk") return move_mode::walk;
  if (s == "fly") return move_mode::fly;
  return std::nullopt;
}

std::optional<move_key> key_from_code(std::string_view code) {
  for (const auto& [name, key] : key_codes)
    if (name == code) return key;
  return std::nullopt;
}

level::camera_doc normalized(level::camera_doc cam) {
  cam.pitch = std::clamp(cam.pitch, -89.0, 89.0);
  cam.yaw = std::fmod(cam.yaw + 180.0, 360.0);
  if (cam.yaw < 0) cam.yaw += 360.0;
  cam.yaw -= 180.0;
  return cam;
}

bool moves(key_set keys) {
  key_set without_run = keys;
  without_run.reset(unsigned(move_key::run));
  return without_run.any();
}

namespace {

// What held keys ask for: speeds along and across the yaw and up (m/s), and
// turn rates (degrees/s).
struct key_motion {
  double forward = 0, strafe = 0, vertical = 0, yaw_rate = 0, pitch_rate = 0;
};

key_motion motion_of(key_set keys) {
  key_motion m;
  const double speed = walk_speed * (held(keys, move_key::run) ? run_factor : 1.0);
  m.forward = axis(keys, move_key::forward, move_key::back);
  m.strafe = axis(keys, move_key::right, move_key::left);
  if (m.forward != 0 && m.strafe != 0) {
    // Diagonally no faster than straight on.
    m.forward *= std::numbers::sqrt2 / 2;
    m.strafe *= std::numbers::sqrt2 / 2;
  }
  m.forward *= speed;
  m.strafe *= speed;
  m.vertical = speed * axis(keys, move_key::up, move_key::down);
  m.yaw_rate = turn_speed * axis(keys, move_key::turn_left, move_key::turn_right);
  m.pitch_rate = turn_speed * axis(keys, move_key::look_up, move_key::look_down);
  return m;
}

}  // namespace

level::camera_doc integrate_camera(level::camera_doc cam, key_set keys, double dt) {
  if (!(dt > 0) || !moves(keys)) return cam;
  const key_motion m = motion_of(keys);
  // World velocity at yaw t: forward * (-sin t, -cos t) + strafe * (cos t, -sin t)
  // in (x, z). Its integral over the turn is exact, in closed form.
  const double y0 = radians(cam.yaw);
  const double y1 = radians(cam.yaw + m.yaw_rate * dt);
  double int_sin, int_cos;  // integrals of sin(yaw) and cos(yaw) over dt
  if (m.yaw_rate == 0) {
    int_sin = std::sin(y0) * dt;
    int_cos = std::cos(y0) * dt;
  } else {
    const double w = radians(m.yaw_rate);
    int_sin = (std::cos(y0) - std::cos(y1)) / w;
    int_cos = (std::sin(y1) - std::sin(y0)) / w;
  }
  cam.position[0] += -m.forward * int_sin + m.strafe * int_cos;
  cam.position[2] += -m.forward * int_cos - m.strafe * int_sin;
  cam.position[1] += m.vertical * dt;
  cam.yaw += m.yaw_rate * dt;
  cam.pitch += m.pitch_rate * dt;
  return normalized(cam);
}

render::camera to_render_camera(const level::camera_doc& cam) {
  render::camera out;
  out.position = {float(cam.position[0]), float(cam.position[1]), float(cam.position[2])};
  out.yaw = float(cam.yaw);
  out.pitch = float(cam.pitch);
  return out;
}

camera_rig::camera_rig(level::camera_doc start, clock::time_point now)
    : cam_(normalized(start)), last_(now), last_key_(now) {}

bool camera_rig::advance(clock::time_point now) {
  if (now <= last_) return false;
  if (!moving()) {
    last_ = now;
    return false;
  }
  const level::camera_doc before = cam_;
  const clock::time_point release = last_key_ + held_keys_timeout;
  const clock::time_point until = std::min(now, std::max(release, last_));
  const double held_for = std::chrono::duration<double>(until - last_).count();
  if (walking()) {
    walk(held_, held_for);
    // Falling on after the keys were let go.
    walk({}, std::chrono::duration<double>(now - until).count());
  } else {
    cam_ = integrate_camera(cam_, held_, held_for);
  }
  if (now >= release) held_.reset();
  last_ = now;
  return cam_ != before;
}

void camera_rig::walk(key_set keys, double dt) {
  // A strand held up longer than this does not make the walker leap: the
  // rest of the time is dropped.
  constexpr double max_walk = 0.5;
  dt = std::min(dt, max_walk);
  const key_motion m = motion_of(keys);
  const bool jump = held(keys, move_key::up);
  while (dt > 1e-9 && (moves(keys) || !walker_.grounded)) {
    const double h = std::min(dt, collision::max_substep);
    dt -= h;
    cam_.yaw += m.yaw_rate * h;
    cam_.pitch += m.pitch_rate * h;
    cam_ = normalized(cam_);
    const double y = radians(cam_.yaw);
    const glm::dvec2 v(-m.forward * std::sin(y) + m.strafe * std::cos(y),
                       -m.forward * std::cos(y) - m.strafe * std::sin(y));
    walker_ = collision::walk_step(*world_, walker_, {v, jump}, h);
  }
  cam_.position = {walker_.feet.x, walker_.feet.y + eye_height, walker_.feet.z};
}

void camera_rig::place_walker() {
  const glm::dvec3 eye(cam_.position[0], cam_.position[1], cam_.position[2]);
  const glm::dvec3 feet = eye - glm::dvec3(0, eye_height, 0);
  // No room within reach: the camera stays, and walking pushes it out from there.
  walker_.feet = collision::free_spot(*world_, feet).value_or(feet);
  shut_in_ = collision::shut_in(*world_, walker_.feet);
  walker_.vertical_speed = 0;
  walker_.grounded = false;
  cam_.position = {walker_.feet.x, walker_.feet.y + eye_height, walker_.feet.z};
}

void camera_rig::attach(std::shared_ptr<const collision::world> world, clock::time_point now) {
  advance(now);
  const bool had = world_ != nullptr;
  world_ = std::move(world);
  if (!had && walking()) place_walker();
}

bool camera_rig::settle(clock::time_point now) {
  advance(now);
  if (!walking()) return false;
  const level::camera_doc before = cam_;
  walker_.grounded = false;
  const glm::dvec3 eye(cam_.position[0], cam_.position[1], cam_.position[2]);
  const glm::dvec3 feet = eye - glm::dvec3(0, eye_height, 0);
  // Shut in where it was not before: a solid put round the walker. Where it
  // already was (a room wound inward), staying is all there is.
  const bool shut_in = collision::shut_in(*world_, feet);
  if (!collision::clear_of_triangles(*world_, feet) || (shut_in && !shut_in_))
    place_walker();
  else
    shut_in_ = shut_in;
  return cam_ != before;
}

void camera_rig::set_mode(move_mode m, clock::time_point now) {
  advance(now);
  if (m == mode_) return;
  mode_ = m;
  if (walking()) place_walker();
}

void camera_rig::key(std::string_view code, bool down, clock::time_point now) {
  advance(now);
  last_key_ = now;
  if (auto k = key_from_code(code)) held_.set(unsigned(*k), down);
}

void camera_rig::keys(const std::vector<std::string>& down, clock::time_point now) {
  advance(now);
  last_key_ = now;
  held_.reset();
  for (const std::string& code : down)
    if (auto k = key_from_code(code)) held_.set(unsigned(*k));
}

void camera_rig::look(double dyaw, double dpitch) {
  cam_.yaw += dyaw;
  cam_.pitch += dpitch;
  cam_ = normalized(cam_);
}

void camera_rig::teleport(const std::optional<level::vec3>& position, std::optional<double> yaw,
                          std::optional<double> pitch) {
  if (position) cam_.position = *position;
  if (yaw) cam_.yaw = *yaw;
  if (pitch) cam_.pitch = *pitch;
  cam_ = normalized(cam_);
  if (walking() && position) place_walker();
}

}  // namespace roomcast::server
