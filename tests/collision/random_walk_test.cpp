// The property of walking: random key sequences never put the capsule into
// the geometry nor out of the house. ROOMCAST_WALK_SEQUENCES sets how many
// sequences of 5 s each a level gets (default 30; 10000 for the full run of
// docs/performance.md "Walking").

#include <cmath>
#include <cstdlib>
#include <numbers>
#include <random>
#include <string>
#include <utility>
#include <vector>

#include <gtest/gtest.h>
#include <glm/geometric.hpp>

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
  return n > 0 ? n : 30;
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

// A closed room of public models held in tests/models (their sources and
// terms in its README): two Cornell boxes (0.55 units a side, open at z = 0)
// at 1/100, the second turned to face the first, so that their open sides
// meet in a 5.5 x 5.5 x 11.2 m room with four blocks; along the seam, on the
// floor, the Utah teapot, the Stanford bunny and Spot, and Suzanne in a corner.
level::level_doc public_models_level() {
  const auto model = [](std::string asset, level::vec3 position, double scale, double turn = 0) {
    level::model_doc m;
    m.asset = std::move(asset);
    m.position = position;
    m.scale = {scale, scale, scale};
    m.rotation = {0, turn, 0};
    return m;
  };
  level::model_doc a = model("cornell_box.obj", {0, 0, 0}, 0.01);
  a.pivot = "origin";
  // Half a turn about y maps x to 5.528 - x: its green wall meets the first's red one.
  level::model_doc b = model("cornell_box.obj", {5.528, 0, 0}, 0.01, 180);
  b.pivot = "origin";
  level::level_doc doc;
  doc.models = {a,
                b,
                model("teapot.obj", {1.1, 0, 0}, 0.2),
                model("stanford-bunny.obj", {2.6, 0, 0}, 5),
                model("spot.obj", {4.0, 0, 0.1}, 0.5, 60),
                model("suzanne.obj", {5.0, 0, -4.0}, 0.3, -30)};
  doc.spawn.position = {0.5, 1.7, -1.5};
  return doc;
}

TEST(random_walk, stays_out_of_the_walls_and_inside_the_default_level) {
  const auto levels = test::source_dir() / "levels";
  level_world lw(levels, read_level(levels / "default.json"));
  ASSERT_LE(overlap_depth(lw.w, lw.spawn_feet), 0.001);
  // The house: x -8..7, z -7..8 inside its 0.2 m walls, floor 0, ceiling 3.2.
  random_walks(lw.w, lw.spawn_feet, {{-8, -0.02, -7}, {7, 3.2, 8}}, sequences());
}

TEST(random_walk, stays_out_of_the_walls_and_inside_the_public_models_level) {
  const auto models = test::source_dir() / "tests" / "models";
  level_world lw(models, public_models_level());
  ASSERT_TRUE(fits(lw.w, lw.spawn_feet));
  // Inside the two boxes' walls, floor and ceiling.
  random_walks(lw.w, lw.spawn_feet, {{-0.05, -0.02, -5.6}, {5.6, 5.5, 5.6}}, sequences());
}

// Which room of the default level (levels/generate_default.py) the feet
// stand in; none in a wall's thickness or a doorway.
std::string room_of(const glm::dvec3& feet) {
  if (std::abs(feet.x) < 0.1 || std::abs(feet.z) < 0.1) return "";
  if (feet.z > 0) return feet.x < 0 ? "hall" : "store";
  return feet.x < 0 ? "gallery" : "study";
}

// A walker led through the default level leg by leg, every step out of the
// geometry, noting the rooms it passes through and its ticks in the air.
struct default_level : ::testing::Test {
  static constexpr double speed = 1.5;  // m/s, a stroll
  const std::filesystem::path levels = test::source_dir() / "levels";
  level_world lw{levels, read_level(levels / "default.json")};
  walker s{lw.spawn_feet, 0, false};
  std::vector<std::string> rooms{room_of(lw.spawn_feet)};
  int airborne_ticks = 0;

  void step(glm::dvec2 velocity) {
    s = walk_step(lw.w, s, {velocity, false}, max_substep);
    if (!s.grounded) ++airborne_ticks;
    ASSERT_LE(overlap_depth(lw.w, s.feet), 0.001) << "at " << s.feet.x << " " << s.feet.y << " " << s.feet.z;
    const std::string r = room_of(s.feet);
    if (!r.empty() && r != rooms.back()) rooms.push_back(r);
  }

  // Walks straight toward (x, z) until within 5 cm or `limit` seconds are up
  // (by default the way's length at `speed` and 3 s more); whether it got there.
  bool go(double x, double z, double limit = 0) {
    const glm::dvec2 to(x, z);
    const auto left = [&] { return to - glm::dvec2(s.feet.x, s.feet.z); };
    if (limit == 0) limit = glm::length(left()) / speed + 3;
    for (double t = 0; t < limit && glm::length(left()) >= 0.05; t += max_substep) {
      const double d = glm::length(left());
      step(left() / d * std::min(speed, d / max_substep));
      if (HasFatalFailure()) return false;
    }
    return glm::length(left()) < 0.05;
  }
};

TEST_F(default_level, a_walk_round_the_loop_climbs_the_stairs_falls_off_and_not_onto_the_block) {
  // The hall to the store through the doorway at x = 0, z 3.3..4.7.
  ASSERT_TRUE(go(-4, 4));
  ASSERT_TRUE(go(-1, 4));
  ASSERT_TRUE(go(1, 4));
  ASSERT_TRUE(go(3.3, 4));
  ASSERT_TRUE(go(3.3, 5.8));
  EXPECT_NEAR(s.feet.y, 0, 0.02);

  // Up the five 0.17 m steps (rising toward -x from x = 2.75) onto the raised
  // floor (x 0.15..1.25, z 5.0..6.6, 1.02 m high).
  ASSERT_TRUE(go(0.7, 5.8));
  EXPECT_TRUE(s.grounded);
  EXPECT_NEAR(s.feet.y, 1.02, 0.02);

  // North off its edge at z = 5.0: from the first tick in the air to the
  // landing takes the time of a free fall of 1.02 m, h = g t^2 / 2, counted
  // in simulated ticks.
  airborne_ticks = 0;
  ASSERT_TRUE(go(0.7, 3.8));
  for (int i = 0; i < 120 && !s.grounded; ++i) step({0, 0});
  EXPECT_TRUE(s.grounded);
  EXPECT_NEAR(s.feet.y, 0, 0.02);
  const double expected = std::sqrt(2 * 1.02 / 9.81);
  EXPECT_NEAR(airborne_ticks * max_substep, expected, 0.1 * expected);

  // The 0.6 m block (x 4.5..5.5, z 2..3) stops a walker on its north side.
  ASSERT_TRUE(go(5, 4));
  EXPECT_FALSE(go(5, 1.5, 3));
  EXPECT_NEAR(s.feet.y, 0, 0.02);
  EXPECT_GT(s.feet.z, 3 + 0.25 - 0.02);

  // The store to the study (doorway at z = 0, x 2.9..4.1), the study to the
  // gallery (x = 0, z -4.1..-2.9), the gallery to the hall (z = 0, x -5..-3)
  // and back to the spawn.
  for (const auto& [x, z] : {std::pair{3.5, 3.5},
                             {3.5, 1.0},
                             {3.5, -1.0},
                             {2.0, -3.5},
                             {-1.0, -3.5},
                             {-4.0, -3.5},
                             {-4.0, -1.0},
                             {-4.0, 1.0},
                             {-4.0, 4.0},
                             {-4.0, 7.0}})
    ASSERT_TRUE(go(x, z)) << "on the way to " << x << " " << z << ", stuck at " << s.feet.x << " "
                          << s.feet.z;
  EXPECT_NEAR(s.feet.y, 0, 0.02);
  EXPECT_EQ(rooms, (std::vector<std::string>{"hall", "store", "study", "gallery", "hall"}));
}

}  // namespace
}  // namespace roomcast::collision
