// roomcast-bench-embree: the collision library choice, measured. For the
// levels of roomcast-bench-collision, Bullet (the collision world walking
// uses) against Embree 3 on what both can do: building the acceleration
// structure of a level (each asset's mesh once, each model an instance of
// it, in both) and casting rays (the ground probe and the closed-solid test
// of walking are rays). The walker's main query, sweeping its capsule, has
// no Embree counterpart: it would be code of the project's own. Built only
// where libembree-dev is installed; not part of the tests. See
// docs/performance.md "Walking".
//
//   roomcast-bench-embree [rays]     (default 200000)

#include <embree3/rtcore.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <map>
#include <random>
#include <stdexcept>
#include <vector>

#include <glm/gtc/type_ptr.hpp>

#include "bench/collision/collision_levels.hpp"
#include "collision/collision_world.hpp"
#include "level/asset_store.hpp"
#include "renderer/transform.hpp"

namespace {

using namespace roomcast;
using clock_type = std::chrono::steady_clock;

double ms_since(clock_type::time_point t0) {
  return std::chrono::duration<double, std::milli>(clock_type::now() - t0).count();
}

// An Embree scene of `s`: one child scene per mesh, one instance per model.
struct embree_level {
  RTCDevice device;
  RTCScene scene;
  std::vector<RTCScene> meshes;
  ~embree_level() {
    rtcReleaseScene(scene);
    for (RTCScene m : meshes) rtcReleaseScene(m);
  }
};

RTCScene mesh_scene(RTCDevice device, const render::mesh& m) {
  RTCScene child = rtcNewScene(device);
  RTCGeometry g = rtcNewGeometry(device, RTC_GEOMETRY_TYPE_TRIANGLE);
  auto* v = static_cast<float*>(rtcSetNewGeometryBuffer(g, RTC_BUFFER_TYPE_VERTEX, 0, RTC_FORMAT_FLOAT3,
                                                        3 * sizeof(float), m.positions.size()));
  for (std::size_t i = 0; i < m.positions.size(); ++i) {
    v[3 * i] = m.positions[i].x;
    v[3 * i + 1] = m.positions[i].y;
    v[3 * i + 2] = m.positions[i].z;
  }
  auto* idx = static_cast<unsigned*>(rtcSetNewGeometryBuffer(g, RTC_BUFFER_TYPE_INDEX, 0, RTC_FORMAT_UINT3,
                                                             3 * sizeof(unsigned), m.triangle_count()));
  std::copy(m.indices.begin(), m.indices.end(), idx);
  rtcCommitGeometry(g);
  rtcAttachGeometry(child, g);
  rtcReleaseGeometry(g);
  rtcCommitScene(child);
  return child;
}

void build(embree_level& e, const render::scene& s) {
  e.scene = rtcNewScene(e.device);
  std::map<const render::mesh*, RTCScene> made;
  for (const render::model_instance& m : s.models) {
    auto [it, fresh] = made.try_emplace(m.mesh.get(), nullptr);
    if (fresh) {
      it->second = mesh_scene(e.device, *m.mesh);
      e.meshes.push_back(it->second);
    }
    RTCGeometry inst = rtcNewGeometry(e.device, RTC_GEOMETRY_TYPE_INSTANCE);
    rtcSetGeometryInstancedScene(inst, it->second);
    const glm::mat4 world(render::model_matrix(m));
    rtcSetGeometryTransform(inst, 0, RTC_FORMAT_FLOAT4X4_COLUMN_MAJOR, glm::value_ptr(world));
    rtcCommitGeometry(inst);
    rtcAttachGeometry(e.scene, inst);
    rtcReleaseGeometry(inst);
  }
  rtcCommitScene(e.scene);
}

struct probe {
  glm::dvec3 from, to;
};

// Rays of 3 m from points above the level's floor (within half_x and
// half_z of `centre`), in all directions: the lengths walking casts.
std::vector<probe> probes(const glm::dvec3& centre, double half_x, double half_z, int n) {
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> u(-1, 1);
  std::vector<probe> out;
  for (int i = 0; i < n; ++i) {
    const glm::dvec3 from =
        centre + glm::dvec3(u(rng) * half_x, 0.1 + 1.6 * (u(rng) + 1) / 2, u(rng) * half_z);
    glm::dvec3 d(u(rng), u(rng), u(rng));
    if (glm::length(d) < 1e-3) d = {0, -1, 0};
    out.push_back({from, from + glm::normalize(d) * 3.0});
  }
  return out;
}

void report(const char* name, const render::scene& s, const glm::dvec3& centre, double half_x, double half_z,
            int n, RTCDevice device) {
  collision::world w;
  auto t0 = clock_type::now();
  w.sync(s);
  const double bullet_build = ms_since(t0);
  embree_level e{device, nullptr, {}};
  t0 = clock_type::now();
  build(e, s);
  const double embree_build = ms_since(t0);

  const std::vector<probe> rays = probes(centre, half_x, half_z, n);
  int bullet_hits = 0, embree_hits = 0;
  t0 = clock_type::now();
  for (const probe& p : rays) bullet_hits += w.ray(p.from, p.to) ? 1 : 0;
  const double bullet_ms = ms_since(t0);
  RTCIntersectContext context;
  rtcInitIntersectContext(&context);
  t0 = clock_type::now();
  for (const probe& p : rays) {
    RTCRayHit rh{};
    const glm::dvec3 d = p.to - p.from;
    rh.ray.org_x = float(p.from.x);
    rh.ray.org_y = float(p.from.y);
    rh.ray.org_z = float(p.from.z);
    rh.ray.dir_x = float(d.x);
    rh.ray.dir_y = float(d.y);
    rh.ray.dir_z = float(d.z);
    rh.ray.tnear = 0;
    rh.ray.tfar = 1;
    rh.ray.mask = ~0u;
    rh.hit.geomID = RTC_INVALID_GEOMETRY_ID;
    rtcIntersect1(e.scene, &context, &rh);
    embree_hits += rh.hit.geomID != RTC_INVALID_GEOMETRY_ID ? 1 : 0;
  }
  const double embree_ms = ms_since(t0);
  std::printf("| %s | %llu | %.1f | %.1f | %.2f | %.2f | %d / %d |\n", name,
              static_cast<unsigned long long>(w.triangles()), bullet_build, embree_build,
              bullet_ms * 1000.0 / n, embree_ms * 1000.0 / n, bullet_hits, embree_hits);
}

}  // namespace

int main(int argc, char** argv) {
  const int n = argc > 1 ? std::max(1000, std::atoi(argv[1])) : 200000;
  // One build thread, as the session's collision world builds on one.
  RTCDevice device = rtcNewDevice("threads=1");
  if (!device) {
    std::fprintf(stderr, "roomcast-bench-embree: no Embree device\n");
    return 1;
  }
  level::asset_store assets(std::filesystem::path(ROOMCAST_SOURCE_DIR) / "levels");
  const render::scene house = bench::default_scene(assets);
  render::scene many;
  for (int k = 0; k < 20; ++k)
    for (render::model_instance m : house.models) {
      m.position.x += 20.0f * float(k);
      many.models.push_back(m);
    }
  std::printf(
      "| level | triangles | Bullet build ms | Embree build ms | Bullet ray us | Embree ray us | hits |\n");
  std::printf("|---|---:|---:|---:|---:|---:|---:|\n");
  report("default level", house, {0, 0, 0}, 8, 8, n, device);
  report("default x20", many, {190, 0, 0}, 198, 8, n, device);
  report("1M-triangle ground", bench::ground_scene(708), {0, 0, 0}, 15, 15, n, device);
  rtcReleaseDevice(device);
  return 0;
}
