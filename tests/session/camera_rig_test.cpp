#include "server/session/camera_rig.hpp"

#include "tests/collision/box_scene.hpp"

#include <gtest/gtest.h>

#include <cmath>

namespace roomcast::server {
namespace {

using namespace std::chrono_literals;

key_set keys(std::initializer_list<move_key> ks) {
  key_set s;
  for (move_key k : ks) s.set(unsigned(k));
  return s;
}

level::camera_doc at_origin(double yaw = 0, double pitch = 0) {
  level::camera_doc c;
  c.position = {0, 0, 0};
  c.yaw = yaw;
  c.pitch = pitch;
  return c;
}

void expect_near(const level::vec3& got, const level::vec3& want, double eps = 1e-9) {
  for (int i = 0; i < 3; ++i) EXPECT_NEAR(got[i], want[i], eps) << "component " << i;
}

TEST(CameraRig, KeyCodes) {
  EXPECT_EQ(key_from_code("KeyW"), move_key::forward);
  EXPECT_EQ(key_from_code("ArrowLeft"), move_key::turn_left);
  EXPECT_EQ(key_from_code("KeyJ"), move_key::turn_left);
  EXPECT_EQ(key_from_code("ShiftRight"), move_key::run);
  EXPECT_EQ(key_from_code("Space"), move_key::up);
  EXPECT_FALSE(key_from_code("KeyQ"));
  EXPECT_FALSE(key_from_code("keyw"));
}

TEST(CameraRig, WalkingForwardFollowsYaw) {
  expect_near(integrate_camera(at_origin(), keys({move_key::forward}), 0.5).position, {0, 0, -1.5});
  expect_near(integrate_camera(at_origin(90), keys({move_key::forward}), 1).position, {-3, 0, 0});
  expect_near(integrate_camera(at_origin(), keys({move_key::back}), 1).position, {0, 0, 3});
  expect_near(integrate_camera(at_origin(), keys({move_key::right}), 1).position, {3, 0, 0});
  expect_near(integrate_camera(at_origin(), keys({move_key::left}), 1).position, {-3, 0, 0});
}

TEST(CameraRig, PitchDoesNotMakeYouFly) {
  const level::camera_doc c = integrate_camera(at_origin(0, 60), keys({move_key::forward}), 1);
  expect_near(c.position, {0, 0, -3});
  EXPECT_DOUBLE_EQ(c.pitch, 60);
}

TEST(CameraRig, RunDoublesAndUpDownAreVertical) {
  expect_near(integrate_camera(at_origin(), keys({move_key::forward, move_key::run}), 1).position,
              {0, 0, -6});
  expect_near(integrate_camera(at_origin(), keys({move_key::up}), 1).position, {0, 3, 0});
  expect_near(integrate_camera(at_origin(), keys({move_key::down}), 0.5).position, {0, -1.5, 0});
  EXPECT_FALSE(moves(keys({move_key::run})));
  expect_near(integrate_camera(at_origin(), keys({move_key::run}), 1).position, {0, 0, 0});
}

TEST(CameraRig, OppositeKeysCancelAndDiagonalsAreNotFaster) {
  expect_near(integrate_camera(at_origin(), keys({move_key::forward, move_key::back}), 1).position,
              {0, 0, 0});
  const level::vec3 p = integrate_camera(at_origin(), keys({move_key::forward, move_key::right}), 1).position;
  EXPECT_NEAR(std::hypot(p[0], p[2]), 3.0, 1e-9);
}

TEST(CameraRig, LookKeysTurnAndPitchIsClamped) {
  EXPECT_DOUBLE_EQ(integrate_camera(at_origin(), keys({move_key::turn_left}), 0.5).yaw, 45);
  EXPECT_DOUBLE_EQ(integrate_camera(at_origin(), keys({move_key::turn_right}), 0.5).yaw, -45);
  EXPECT_DOUBLE_EQ(integrate_camera(at_origin(), keys({move_key::look_up}), 0.5).pitch, 45);
  EXPECT_DOUBLE_EQ(integrate_camera(at_origin(), keys({move_key::look_up}), 5).pitch, 89);
  EXPECT_DOUBLE_EQ(integrate_camera(at_origin(), keys({move_key::look_down}), 5).pitch, -89);
  EXPECT_DOUBLE_EQ(integrate_camera(at_origin(170), keys({move_key::turn_left}), 0.5).yaw, -145);
}

TEST(CameraRig, IntegrationDoesNotDependOnTheStepSize) {
  const key_set held = keys({move_key::forward, move_key::turn_left, move_key::right, move_key::look_up});
  const level::camera_doc once = integrate_camera(at_origin(10, 0), held, 2.0);
  level::camera_doc stepped = at_origin(10, 0);
  for (int i = 0; i < 200; ++i) stepped = integrate_camera(stepped, held, 0.01);
  expect_near(stepped.position, once.position, 1e-9);
  EXPECT_NEAR(stepped.yaw, once.yaw, 1e-9);
  EXPECT_NEAR(stepped.pitch, once.pitch, 1e-9);
  // Turning while walking follows a circle: after a full turn you are back.
  const level::camera_doc circle =
      integrate_camera(at_origin(), keys({move_key::forward, move_key::turn_left}), 4.0);
  expect_near(circle.position, {0, 0, 0}, 1e-9);
}

TEST(CameraRig, RigIntegratesOverRealTime) {
  const auto t0 = camera_rig::clock::time_point{} + 100s;
  camera_rig rig(at_origin(), t0);
  rig.key("KeyW", true, t0);
  EXPECT_TRUE(rig.moving());
  EXPECT_TRUE(rig.advance(t0 + 250ms));
  expect_near(rig.camera().position, {0, 0, -0.75});
  rig.key("KeyW", false, t0 + 500ms);
  expect_near(rig.camera().position, {0, 0, -1.5});
  EXPECT_FALSE(rig.moving());
  EXPECT_FALSE(rig.advance(t0 + 2s));
  expect_near(rig.camera().position, {0, 0, -1.5});
}

TEST(CameraRig, KeysReplacesTheHeldSet) {
  const auto t0 = camera_rig::clock::time_point{} + 100s;
  camera_rig rig(at_origin(), t0);
  rig.keys({"KeyW", "ShiftLeft", "KeyQ"}, t0);
  rig.keys({"KeyD"}, t0 + 500ms);  // ran forward for 0.5 s
  rig.keys({}, t0 + 1s);           // walked right for 0.5 s
  expect_near(rig.camera().position, {1.5, 0, -3});
  EXPECT_FALSE(rig.moving());
}

TEST(CameraRig, StuckKeysAreReleased) {
  const auto t0 = camera_rig::clock::time_point{} + 100s;
  camera_rig rig(at_origin(), t0);
  rig.key("KeyW", true, t0);
  rig.advance(t0 + 10s);  // no refresh came: it stops after held_keys_timeout
  expect_near(rig.camera().position, {0, 0, -3.0 * std::chrono::duration<double>(held_keys_timeout).count()});
  EXPECT_FALSE(rig.moving());
}

TEST(CameraRig, LookAndTeleport) {
  camera_rig rig(at_origin());
  rig.look(-2.5, 1);
  EXPECT_DOUBLE_EQ(rig.camera().yaw, -2.5);
  EXPECT_DOUBLE_EQ(rig.camera().pitch, 1);
  rig.look(0, 200);
  EXPECT_DOUBLE_EQ(rig.camera().pitch, 89);
  rig.teleport(level::vec3{1, 2, 3}, 370.0, -120.0);
  expect_near(rig.camera().position, {1, 2, 3});
  EXPECT_DOUBLE_EQ(rig.camera().yaw, 10);
  EXPECT_DOUBLE_EQ(rig.camera().pitch, -89);
  rig.teleport(std::nullopt, std::nullopt, 5.0);
  expect_near(rig.camera().position, {1, 2, 3});
  EXPECT_DOUBLE_EQ(rig.camera().pitch, 5);
}

}  // namespace
}  // namespace roomcast::server

namespace roomcast::server {
namespace {

// A floor and a 0.2 m wall across z = -1.2..-1, as a session's collision world.
std::shared_ptr<collision::world> walled_world() {
  auto w = std::make_shared<collision::world>();
  render::scene s;
  s.models.push_back(
      test::placed(test::box_mesh({{{-5, -0.2f, -5}, {5, 0, 5}}, {{-5, 0, -1.2f}, {5, 3, -1}}})));
  w->sync(s);
  return w;
}

TEST(CameraRig, WalkingStopsAtTheWallAndFlyingPassesIt) {
  const auto t0 = camera_rig::clock::now();
  level::camera_doc start;
  start.position = {0, eye_height, 2};
  camera_rig rig(start, t0);
  rig.attach(walled_world(), t0);
  EXPECT_EQ(rig.mode(), move_mode::walk);
  rig.keys({"KeyW", "ShiftLeft"}, t0);
  for (int i = 1; i <= 10; ++i) rig.advance(t0 + i * 100ms);  // 1 s at 6 m/s
  EXPECT_NEAR(rig.camera().position[2], -1 + 0.25, 0.02);
  EXPECT_NEAR(rig.camera().position[1], eye_height, 0.02);

  rig.set_mode(move_mode::fly, t0 + 1s);
  rig.keys({"KeyW", "ShiftLeft"}, t0 + 1s);
  rig.advance(t0 + 1500ms);
  EXPECT_LT(rig.camera().position[2], -1.5);

  // Flying off inside the wall: out to the nearest free spot.
  rig.keys({}, t0 + 1500ms);
  rig.teleport(level::vec3{0, eye_height, -1.1}, std::nullopt, std::nullopt);
  rig.set_mode(move_mode::walk, t0 + 1600ms);
  const double z = rig.camera().position[2];
  EXPECT_TRUE(z >= -1 + 0.24 || z <= -1.2 - 0.24) << z;
}

// A walker standing at the origin of world `w`, 0.1 s after `t0`.
camera_rig walker_at_origin(const std::shared_ptr<collision::world>& w, camera_rig::clock::time_point t0) {
  level::camera_doc start;
  start.position = {0, eye_height, 0};
  camera_rig rig(start, t0);
  rig.attach(w, t0);
  rig.advance(t0 + 100ms);
  return rig;
}

TEST(CameraRig, ABlockPutRoundAWalkerPutsThemOutside) {
  const auto t0 = camera_rig::clock::now();
  auto w = std::make_shared<collision::world>();
  render::scene s;
  s.models.push_back(test::placed(test::box_mesh({{{-5, -0.2f, -5}, {5, 0, 5}}})));
  w->sync(s);
  camera_rig rig = walker_at_origin(w, t0);
  // A closed 4 m block round the walker: no face within the capsule's reach.
  s.models.push_back(test::placed(test::box_mesh({{{-2, 0, -2}, {2, 4, 2}}})));
  w->sync(s);
  EXPECT_TRUE(rig.settle(t0 + 200ms));
  const level::vec3& p = rig.camera().position;
  EXPECT_GE(std::max(std::abs(p[0]), std::abs(p[2])), 2 + 0.25 - 0.01) << p[0] << " " << p[2];
}

TEST(CameraRig, InARoomWoundInwardAnEditElsewhereLeavesTheWalkerBe) {
  // A closed box wound outward as the room, over a slab, in the void: inside
  // both counts as shut in, and within reach there is no ground out of them.
  const auto t0 = camera_rig::clock::now();
  auto w = std::make_shared<collision::world>();
  render::scene s;
  s.models.push_back(test::placed(test::box_mesh({{{-2, 0, -2}, {2, 3.5f, 2}}})));
  s.models.push_back(test::placed(test::box_mesh({{{-2, -3, -2}, {2, -0.05f, 2}}})));
  w->sync(s);
  camera_rig rig = walker_at_origin(w, t0);
  expect_near(rig.camera().position, {0, eye_height, 0}, 1e-6);
  s.models.push_back(test::placed(test::box_mesh({{{-1.9f, 0, -1.9f}, {-1.5f, 0.5f, -1.5f}}})));
  w->sync(s);
  EXPECT_FALSE(rig.settle(t0 + 200ms));
  expect_near(rig.camera().position, {0, eye_height, 0}, 1e-6);
}

}  // namespace
}  // namespace roomcast::server
