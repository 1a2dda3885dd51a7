#include "collision/walker.hpp"

#include <cmath>

#include <gtest/gtest.h>
#include <glm/geometric.hpp>

#include "collision/collision_world.hpp"
#include "tests/collision/box_scene.hpp"

namespace roomcast::collision {
namespace {

using test::box;

// A 10 x 10 m room with 0.2 m walls 3 m high round a floor at y = 0; along
// the east wall a flight of ten 0.17 m steps, 0.3 m deep, up to a gallery
// 1.7 m high; a 0.6 m plinth in the west half; a 0.2 m wall across the south.
std::vector<box> room_boxes() {
  std::vector<box> b = {
      {{-5, -0.2f, -5}, {5, 0, 5}},        // floor
      {{-5.2f, 0, -5}, {-5, 3, 5}},        // west wall
      {{5, 0, -5}, {5.2f, 3, 5}},          // east wall
      {{-5.2f, 0, -5.2f}, {5.2f, 3, -5}},  // north wall
      {{-5.2f, 0, 5}, {5.2f, 3, 5.2f}},    // south wall
      {{-3, 0, -1}, {-2, 0.6f, 0}},        // the plinth
      {{-1, 0, 3}, {1, 3, 3.2f}},          // a wall standing free
      {{3, 1.53f, -5}, {5, 1.7f, -2.8f}},  // the gallery, east of x = 3
  };
  for (int i = 0; i < 10; ++i) {
    const float z = -2.8f + 0.3f * float(9 - i);
    b.push_back({{3, 0, z - 0.3f}, {5, 0.17f * float(i + 1), z}});
  }
  return b;
}

render::scene room_scene() {
  render::scene s;
  s.models.push_back(test::placed(test::box_mesh(room_boxes())));
  return s;
}

struct walking : ::testing::Test {
  world w;
  walking() { w.sync(room_scene()); }

  // Walks with `velocity` for `seconds`, checking every step stays out of the geometry.
  walker walk(walker s, glm::dvec2 velocity, double seconds, bool jump = false) {
    for (double t = 0; t < seconds; t += max_substep) {
      s = walk_step(w, s, {velocity, jump}, max_substep);
      EXPECT_LE(overlap_depth(w, s.feet), 0.001) << "at " << s.feet.x << " " << s.feet.y << " " << s.feet.z;
    }
    return s;
  }
};

TEST_F(walking, stands_on_the_floor) {
  walker s = walk({{0, 0.5, 0}}, {0, 0}, 1.0);
  EXPECT_TRUE(s.grounded);
  EXPECT_NEAR(s.feet.y, 0, 0.02);
}

TEST_F(walking, a_wall_stops_a_runner_who_slides_along_it) {
  // Mostly west, a little south: stopped by the west wall, still moving south.
  walker s = walk({{-0.5, 0, 1.5}}, {-6, 1}, 1.0);
  EXPECT_LE(s.feet.x, -4.75 + 0.02);
  EXPECT_GE(s.feet.x, -4.75 - 0.001);
  EXPECT_GT(s.feet.z, 2.4);
}

TEST_F(walking, no_speed_tunnels_through_a_thin_wall) {
  // 100 m/s at the 0.2 m free wall at z = 3..3.2, from its north side.
  walker s = walk({{0, 0, 2}}, {0, 100}, 0.5);
  EXPECT_LT(s.feet.z, 3);
}

TEST_F(walking, climbs_the_stairs_to_the_gallery) {
  walker s = walk({{4, 0, 1.5}}, {0, -1.5}, 6.0);
  EXPECT_TRUE(s.grounded);
  EXPECT_NEAR(s.feet.y, 1.7, 0.02);
  EXPECT_LT(s.feet.z, -3);
}

TEST_F(walking, does_not_climb_the_plinth) {
  walker s = walk({{-2.5, 0, 1.5}}, {0, -1.5}, 3.0);
  EXPECT_NEAR(s.feet.y, 0, 0.02);
  EXPECT_GT(s.feet.z, 0);
}

TEST_F(walking, falls_in_the_time_gravity_says) {
  // Off the gallery's edge: 1.7 m to the floor.
  const double h = 1.7;
  walker s{{2.5, h, -4}, 0, false};
  double t = 0;
  while (!s.grounded && t < 5) {
    s = walk_step(w, s, {}, max_substep);
    t += max_substep;
  }
  ASSERT_TRUE(s.grounded);
  const double expected = std::sqrt(2 * h / 9.81);
  EXPECT_NEAR(t, expected, 0.1 * expected);
  EXPECT_NEAR(s.feet.y, 0, 0.02);
}

TEST_F(walking, jumps_and_lands) {
  walker s = walk({{0, 0, 0}}, {0, 0}, 0.2);
  ASSERT_TRUE(s.grounded);
  s = walk_step(w, s, {{0, 0}, true}, max_substep);
  EXPECT_FALSE(s.grounded);
  double top = 0;
  for (int i = 0; i < 120; ++i) {
    s = walk_step(w, s, {}, max_substep);
    top = std::max(top, s.feet.y);
  }
  EXPECT_GT(top, 0.6);
  EXPECT_TRUE(s.grounded);
  EXPECT_NEAR(s.feet.y, 0, 0.02);
}

TEST_F(walking, hovers_where_nothing_is_below) {
  walker s = walk({{20, 5, 20}}, {0, 0}, 1.0);
  EXPECT_NEAR(s.feet.y, 5, 1e-9);
  EXPECT_TRUE(s.grounded) << "a hovering walker rests";
  s = walk(s, {1, 0}, 1.0);
  EXPECT_NEAR(s.feet.y, 5, 1e-9);
  EXPECT_NEAR(s.feet.x, 21, 0.02);
}

TEST_F(walking, a_spot_inside_a_wall_becomes_the_nearest_free_one) {
  const glm::dvec3 inside(0, 0, 3.1);
  ASSERT_GT(overlap_depth(w, inside), 0.1);
  const auto spot = free_spot(w, inside);
  ASSERT_TRUE(spot);
  EXPECT_LE(overlap_depth(w, *spot), 0.001);
  EXPECT_LT(glm::length(*spot - inside), 0.6);
}

TEST(collision_world, a_spot_shut_inside_a_solid_is_not_free) {
  world w;
  render::scene s;
  s.models.push_back(test::placed(test::box_mesh({{{-10, -0.2f, -10}, {10, 0, 10}}})));
  // A closed 4 m block on the floor: a unit cube scaled and turned.
  auto block = test::placed(test::box_mesh({{{-0.5f, 0, -0.5f}, {0.5f, 1, 0.5f}}}), {}, glm::vec3(4));
  block.rotation = {0, 30, 0};
  block.pivot = render::pivot_mode::base;
  s.models.push_back(block);
  w.sync(s);
  const glm::dvec3 inside(0.5, 1, 0.5);  // feet; the capsule's centre 0.9 m higher
  EXPECT_LE(overlap_depth(w, inside), 0.001) << "no face is near: only the solid test can tell";
  EXPECT_TRUE(w.inside_solid(inside + glm::dvec3(0, 0.9, 0)));
  EXPECT_FALSE(fits(w, inside));
  EXPECT_FALSE(w.inside_solid({5, 1, 5})) << "the air between the block and the floor's edge";
  EXPECT_FALSE(w.inside_solid({0, 6, 0})) << "over the block: nothing above";
  const auto spot = free_spot(w, inside);
  ASSERT_TRUE(spot);
  EXPECT_TRUE(fits(w, *spot));
  EXPECT_LT(glm::length(*spot - inside), 3.01);
  EXPECT_GT(glm::length(*spot - inside), 1.5) << "out past the block's faces";
}

// A closed 4 x 3.5 x 4 m box wound outward, used as a room, over a slab 5 cm
// below its floor, in the void: from inside both look solid, and within the
// free-spot search's 3 m there is no ground out of them.
render::scene room_wound_inward() {
  render::scene s;
  s.models.push_back(test::placed(test::box_mesh({{{-2, 0, -2}, {2, 3.5f, 2}}})));
  s.models.push_back(test::placed(test::box_mesh({{{-2, -3, -2}, {2, -0.05f, 2}}})));
  return s;
}

TEST(collision_world, in_a_room_wound_inward_a_spot_clear_of_the_faces_will_do) {
  world w;
  w.sync(room_wound_inward());
  const glm::dvec3 feet(0, 0, 0);
  EXPECT_TRUE(shut_in(w, feet));
  EXPECT_FALSE(fits(w, feet));
  const auto spot = free_spot(w, feet);
  ASSERT_TRUE(spot);
  EXPECT_EQ(*spot, feet);
  // Inside a wall of it: out to a spot clear of the faces.
  const auto out = free_spot(w, {1.9, 0, 0});
  ASSERT_TRUE(out);
  EXPECT_TRUE(clear_of_triangles(w, *out));
  EXPECT_LT(glm::length(*out - glm::dvec3(1.9, 0, 0)), 1.0);
  // A bigger room wound inward is open beyond the solid test's reach.
  world big;
  render::scene s;
  s.models.push_back(test::placed(test::box_mesh({{{-15, 0, -15}, {15, 4, 15}}})));
  big.sync(s);
  EXPECT_TRUE(fits(big, feet));
}

TEST(collision_world, sync_remakes_only_what_changed) {
  world w;
  render::scene s = room_scene();
  const auto crate = test::box_mesh({{{0, 0, 0}, {1, 1, 1}}});
  for (int i = 0; i < 5; ++i) s.models.push_back(test::placed(crate, {float(i) * 2 - 4, 0, -3}));
  EXPECT_EQ(w.sync(s), 6u);
  EXPECT_EQ(w.bodies(), 6u);
  EXPECT_EQ(w.triangles(), 12u * (room_boxes().size() + 5));
  s.models[3].position.y = 1;
  EXPECT_EQ(w.sync(s), 1u);
  s.models.erase(s.models.begin() + 2);
  EXPECT_EQ(w.sync(s), 0u);
  EXPECT_EQ(w.bodies(), 5u);
  EXPECT_EQ(w.sync(s), 0u);
}

TEST(collision_world, a_model_that_does_not_collide_is_walked_through) {
  world w;
  render::scene s = room_scene();
  w.sync(s);
  walker start{{0, 0, 2}, 0, true};
  walker s1 = start;
  for (int i = 0; i < 120; ++i) s1 = walk_step(w, s1, {{0, 3}, false}, max_substep);
  EXPECT_LT(s1.feet.z, 3);
  // The same room without the free wall's mesh colliding: a second copy with collide off.
  s.models[0].collide = false;
  s.models.push_back(test::placed(test::box_mesh({room_boxes()[0]})));
  w.sync(s);
  walker s2 = start;
  for (int i = 0; i < 120; ++i) s2 = walk_step(w, s2, {{0, 3}, false}, max_substep);
  EXPECT_GT(s2.feet.z, 3.5);
}

TEST(collision_world, scaled_and_turned_instances_collide_where_they_are_drawn) {
  world w;
  render::scene s;
  s.models.push_back(test::placed(test::box_mesh({{{-5, -0.2f, -5}, {5, 0, 5}}})));
  // A unit box about its base centre, scaled 2 and turned 90 degrees, at x = 2.
  auto m =
      test::placed(test::box_mesh({{{-0.5f, 0, -0.5f}, {0.5f, 1, 0.5f}}}), {2, 0, 0}, glm::vec3(2, 1, 0.5f));
  m.rotation = {0, 90, 0};
  m.pivot = render::pivot_mode::base;
  s.models.push_back(m);
  w.sync(s);
  // Turned, its 2 m side lies along z and its 0.5 m side along x: x 1.75..2.25.
  EXPECT_GT(overlap_depth(w, {2, 0.01, 0.9}), 0.01);
  EXPECT_LE(overlap_depth(w, {2, 0.01, 1.3}), 0.001);
  EXPECT_GT(overlap_depth(w, {1.6, 0.01, 0}), 0.01);
  EXPECT_LE(overlap_depth(w, {1.4, 0.01, 0}), 0.001);
}

}  // namespace
}  // namespace roomcast::collision
