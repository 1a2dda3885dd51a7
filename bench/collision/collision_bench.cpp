// roomcast-bench-collision: what walking costs the server. For the default
// level and for two levels of over a million triangles (the default level's
// models placed 20 times over, and one ground mesh of 1M triangles): the
// collision world's build time, the cost of one walker's tick (one 1/60 s
// walk step, walking and turning through the level) as median and p99, and
// the cost of the sync after an edit moves one model. A tick is timed in the
// thread's CPU time, so that other processes taking the core do not count;
// the builds and syncs in wall time. See docs/performance.md "Walking".
//
//   roomcast-bench-collision [ticks]     (default 20000)

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <ctime>
#include <memory>
#include <numbers>
#include <string>
#include <vector>

#include "bench/collision/collision_levels.hpp"
#include "collision/collision_world.hpp"
#include "collision/walker.hpp"
#include "level/asset_store.hpp"

namespace {

using namespace roomcast;
using clock_type = std::chrono::steady_clock;

double ms_since(clock_type::time_point t0) {
  return std::chrono::duration<double, std::milli>(clock_type::now() - t0).count();
}

// The CPU time this thread has used, in microseconds.
double thread_cpu_us() {
  timespec t{};
  clock_gettime(CLOCK_THREAD_CPUTIME_ID, &t);
  return double(t.tv_sec) * 1e6 + double(t.tv_nsec) / 1e3;
}

struct figures {
  double median_us, p99_us;
};

// One walker's ticks from `feet`: walking at 3 m/s, turning 60°/s, so it meets walls and stairs.
figures walk_ticks(const collision::world& w, glm::dvec3 feet, int ticks) {
  collision::walker s{feet, 0, false};
  std::vector<double> us;
  us.reserve(std::size_t(ticks));
  double heading = 0;
  for (int t = 0; t < ticks; ++t) {
    heading += std::numbers::pi / 3 * collision::max_substep;
    const glm::dvec2 v(3 * std::sin(heading), -3 * std::cos(heading));
    const double t0 = thread_cpu_us();
    s = collision::walk_step(w, s, {v, t % 300 == 0}, collision::max_substep);
    us.push_back(thread_cpu_us() - t0);
  }
  std::sort(us.begin(), us.end());
  return {us[us.size() / 2], us[std::min(us.size() - 1, us.size() * 99 / 100)]};
}

void report(const char* name, const render::scene& scene, glm::dvec3 feet, int ticks) {
  collision::world w;
  auto t0 = clock_type::now();
  w.sync(scene);
  const double build_ms = ms_since(t0);
  const figures f = walk_ticks(w, feet, ticks);
  // An edit: the last model moves 1 cm; only its body is made again.
  render::scene edited = scene;
  edited.models.back().position.x += 0.01f;
  t0 = clock_type::now();
  const std::size_t remade = w.sync(edited);
  const double edit_ms = ms_since(t0);
  std::printf(
      "%-22s %9llu triangles  build %8.1f ms  tick median %6.1f us  p99 %6.1f us  edit %6.3f ms (%zu "
      "remade)\n",
      name, static_cast<unsigned long long>(w.triangles()), build_ms, f.median_us, f.p99_us, edit_ms, remade);
}

}  // namespace

int main(int argc, char** argv) {
  const int ticks = argc > 1 ? std::max(100, std::atoi(argv[1])) : 20000;
  level::asset_store assets(std::filesystem::path(ROOMCAST_SOURCE_DIR) / "levels");
  const render::scene house = bench::default_scene(assets);
  const glm::dvec3 spawn(-4, 0, 7);
  report("default level", house, spawn, ticks);
  // The house 20 times, 20 m apart: the same meshes, 20 times the instances.
  render::scene many;
  for (int k = 0; k < 20; ++k)
    for (render::model_instance m : house.models) {
      m.position.x += 20.0f * float(k);
      many.models.push_back(m);
    }
  report("default x20", many, spawn, ticks);
  report("1M-triangle ground", bench::ground_scene(708), {0, 0.1, 0}, ticks);
  return 0;
}
