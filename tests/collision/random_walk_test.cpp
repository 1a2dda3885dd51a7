// The property of walking: random key sequences never put the capsule into
// the geometry nor out of the house. ROOMCAST_WALK_SEQUENCES sets how many
// sequences of 5 s each a level gets (default 50; 10000 for the full run of
// docs/performance.md "Walking").

#include <cmath>
#include <cstdlib>
#include <numbers>
#include <random>
#include <string>

#include <gtest/gtest.h>

#include "collision/collision_world.hpp"
#include "collision/walker.hpp"
#include "level/asset_store.hpp"
#include "level/scene_builder.hpp"
#include "tests/test_support.hpp"

namespace roomcast::collision {
namespace {

int sequences() {
  const char* env = std::getenv("ROOMCAST_WALK_SEQUENCES");
  const int n = env ? std::atoi(env) : 0;
  return n > 0 ? n : 50;
}

struct bounds {
  glm::dvec3 lo, hi;
  bool inside(const glm::dvec3& p) const {
    return p.x > lo.x && p.y > lo.y && p.z > lo.z && p.x < hi.x && p.y < hi.y && p.z < hi.z;
  }
};

// Walks `n` random sequences from `spawn` (feet), each 5 s of keys changed
// every 0.1..1 s: a heading turning at up to 90°/s, stand, walk or run, jumps.
void random_walks(const world& w, const glm::dvec3& spawn, const bounds& keep_in, int n) {
  std::mt19937 rng(12);
  std::uniform_real_distribution<double> unit(0, 1);
  for (int seq = 0; seq < n; ++seq) {
    walker s{spawn, 0, false};
    double heading = unit(rng) * 2 * std::numbers::pi, turn = 0, speed = 0, hold = 0;
    bool jump = false;
    for (double t = 0; t < 5; t += max_substep) {
      if ((hold -= max_substep) <= 0) {
        hold = 0.1 + 0.9 * unit(rng);
        turn = (unit(rng) * 2 - 1) * std::numbers::pi / 2;
        speed = std::array{0.0, 3.0, 6.0}[std::size_t(unit(rng) * 3) % 3];
        jump = unit(rng) < 0.2;
      }
      heading += turn * max_substep;
      s = walk_step(w, s, {{speed * std::sin(heading), speed * std::cos(heading)}, jump}, max_substep);
      const double depth = overlap_depth(w, s.feet);
      ASSERT_LE(depth, 0.001) << "sequence " << seq << " at " << t << " s: " << s.feet.x << " " << s.feet.y
                              << " " << s.feet.z;
      ASSERT_TRUE(keep_in.inside(s.feet))
          << "sequence " << seq << " left at " << s.feet.x << " " << s.feet.y << " " << s.feet.z;
    }
  }
}

// A level's scene in a collision world.
struct level_world {
  level::asset_store assets;
  world w;
  glm::dvec3 spawn_feet{0.0};
  level_world(const std::filesystem::path& root, const level::level_doc& doc) : assets(root) {
    auto built = level::build_scene(doc, root, assets);
    if (!built) throw std::runtime_error(built.message());
    w.sync(built->scene);
    const auto& p = doc.spawn.position;
    spawn_feet = {p[0], p[1] - 1.7, p[2]};
  }
};

level::level_doc read_level(const std::filesystem::path& file) {
  level::asset_store assets(file.parent_path());
  auto opened = level::open_level(file, assets);
  if (!opened) throw std::runtime_error(opened.message());
  return opened->level;
}

TEST(random_walk, stays_out_of_the_walls_and_inside_the_default_level) {
  const auto levels = test::source_dir() / "levels";
  level_world lw(levels, read_level(levels / "default.json"));
  ASSERT_LE(overlap_depth(lw.w, lw.spawn_feet), 0.001);
  // The house: x -8..7, z -7..8 inside its 0.2 m walls, floor 0, ceiling 3.2.
  random_walks(lw.w, lw.spawn_feet, {{-8, -0.02, -7}, {7, 3.2, 8}}, sequences());
}

// The scripted walks of the default level's store: up the stairs to the
// raised floor, off its edge, and against the 0.6 m block.
struct default_level : ::testing::Test {
  const std::filesystem::path levels = test::source_dir() / "levels";
  level_world lw{levels, read_level(levels / "default.json")};

  walker walk(walker s, glm::dvec2 velocity, double seconds) {
    for (double t = 0; t < seconds; t += max_substep) s = walk_step(lw.w, s, {velocity, false}, max_substep);
    return s;
  }
};

TEST_F(default_level, the_stairs_are_climbed_and_stepping_off_falls_as_gravity_says) {
  // The steps rise toward -x from x = 2.75 to the raised floor (x 0.15..1.25, 1.02 m high).
  walker s = walk({{3.3, 0, 5.8}, 0, false}, {-1.5, 0}, 3.0);
  ASSERT_TRUE(s.grounded);
  EXPECT_NEAR(s.feet.y, 1.02, 0.02);
  EXPECT_LT(s.feet.x, 1.3);
  // North off its edge (z = 5.0): count from the last step on it to the landing.
  double airborne = 0;
  for (double t = 0; t < 3 && !(airborne > 0 && s.grounded); t += max_substep) {
    s = walk_step(lw.w, s, {{0, -1.5}, false}, max_substep);
    if (!s.grounded) airborne += max_substep;
  }
  ASSERT_TRUE(s.grounded);
  EXPECT_NEAR(s.feet.y, 0, 0.02);
  const double expected = std::sqrt(2 * 1.02 / 9.81);
  EXPECT_NEAR(airborne, expected, 0.1 * expected);
}

TEST_F(default_level, the_block_is_too_high_to_step_onto) {
  // The 0.6 m block stands at x 4.5..5.5, z 2..3.
  walker s = walk({{5.0, 0, 4.0}, 0, false}, {0, -1.5}, 2.0);
  EXPECT_NEAR(s.feet.y, 0, 0.02);
  EXPECT_GT(s.feet.z, 3.0);
}

TEST(random_walk, stays_out_of_the_public_models) {
  // The Cornell box (0.55 units a side) at 1/100: a 5.5 m room open at the
  // front, with its two blocks. Walkers may leave by the open side (and
  // slide off the floor's edge there).
  level::level_doc doc;
  level::model_doc box;
  box.asset = "cornell_box.obj";
  box.scale = {0.01, 0.01, 0.01};
  box.pivot = "origin";
  doc.models.push_back(box);
  doc.spawn.position = {1.0, 1.7, 4.5};
  level_world lw(test::source_dir() / "tests" / "models", doc);
  ASSERT_LE(overlap_depth(lw.w, lw.spawn_feet), 0.001);
  random_walks(lw.w, lw.spawn_feet, {{-1e3, -1e3, -1e3}, {1e3, 1e3, 1e3}}, std::max(1, sequences() / 4));
}

}  // namespace
}  // namespace roomcast::collision
