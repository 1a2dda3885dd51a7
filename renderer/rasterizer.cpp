#include "renderer/rasterizer.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdlib>
#include <cstring>
#include <utility>

#include <oneapi/tbb/blocked_range.h>
#include <oneapi/tbb/parallel_for.h>
#include <oneapi/tbb/task_arena.h>
#include <glm/gtc/type_ptr.hpp>

#include "renderer/clipper.hpp"
#include "renderer/lighting.hpp"
#include "renderer/raster_types.hpp"
#include "renderer/tile_raster.hpp"
#include "renderer/transform.hpp"
#include "renderer/vertex_stage.hpp"

namespace roomcast::render {
namespace {

using detail::clip_vertex;
using detail::shaded_triangle;
using detail::textured_triangle;

// ThreadSanitizer cannot see how libtbb, which is not instrumented, hands tasks
// and their memory between threads, and takes the work of every frame for
// races: in a build with it, frames use the calling thread only.
#if defined(__SANITIZE_THREAD__)
constexpr bool frames_on_one_thread = true;
#else
constexpr bool frames_on_one_thread = false;
#endif

// Triangles per front-end task: large enough to amortise the task, small
// enough to balance two cores on a single big model.
constexpr std::size_t triangles_per_chunk = 4096;
constexpr std::size_t vertices_per_task = 4096;

// One visible model of this frame.
struct model_work {
  const model_instance* model;
  std::size_t first_vertex;  // into the frame's transformed vertices
  glm::mat4 mvp;
  glm::mat4 world;
  glm::mat3 normal;
};

// Triangles binned by tile: (tile, triangle) entries as they come, then
// grouped by tile with a counting sort that keeps their order.
struct tile_bins {
  std::vector<std::uint32_t> entry_tile, entry_triangle;
  std::vector<std::uint32_t> sorted;      // triangle indices grouped by tile
  std::vector<std::uint32_t> tile_start;  // tiles + 1 offsets into `sorted`
  std::vector<std::uint32_t> next;        // write positions while sorting

  void clear() {
    entry_tile.clear();
    entry_triangle.clear();
  }
  // The triangle touches tiles [tx0, tx1] x [ty0, ty1] (inclusive).
  void add(std::uint32_t triangle, int tx0, int ty0, int tx1, int ty1, int tiles_x) {
    for (int ty = ty0; ty <= ty1; ++ty)
      for (int tx = tx0; tx <= tx1; ++tx) {
        entry_tile.push_back(std::uint32_t(ty * tiles_x + tx));
        entry_triangle.push_back(triangle);
      }
  }
  void sort(std::size_t tiles) {
    tile_start.assign(tiles + 1, 0);
    for (std::uint32_t t : entry_tile) ++tile_start[t + 1];
    for (std::size_t i = 0; i < tiles; ++i) tile_start[i + 1] += tile_start[i];
    sorted.resize(entry_tile.size());
    next.assign(tile_start.begin(), tile_start.end() - 1);
    for (std::size_t i = 0; i < entry_tile.size(); ++i) sorted[next[entry_tile[i]]++] = entry_triangle[i];
  }
  // The triangles of tile `t`, in the order they were added.
  std::pair<const std::uint32_t*, const std::uint32_t*> of_tile(std::size_t t) const {
    return {sorted.data() + tile_start[t], sorted.data() + tile_start[t + 1]};
  }
};

// A run of one model's triangles, set up by one task, binned by tile.
struct chunk {
  std::uint32_t model;  // index into model_work
  std::uint32_t first_triangle, end_triangle;
  std::vector<shaded_triangle> triangles;
  tile_bins bins;
  std::uint64_t drawn = 0;
};

struct viewport {
  int width, height, tiles_x, tiles_y;
  detail::clip_bounds bounds;
  float snap_x, snap_y;  // half the window in sub-pixels
};

}  // namespace

struct render_context::impl {
  int threads;
  tbb::task_arena arena;
  std::vector<std::uint32_t> color, ids;
  std::vector<float> depth;
  std::vector<float> block_depth;
  std::vector<detail::vertex_hot> hot;
  std::vector<detail::vertex_cold> cold;
  std::vector<model_work> models;
  std::vector<chunk> chunks;
  std::size_t chunk_count = 0;
  std::vector<float> light_soa;
  std::vector<textured_triangle> sprite_triangles;
  tile_bins sprite_bins;

  explicit impl(int t) : threads(std::max(1, t)), arena(frames_on_one_thread ? 1 : threads) {}
};

render_context::render_context(int threads) : impl_(std::make_unique<impl>(threads)) {}
render_context::~render_context() = default;
int render_context::threads() const {
  return impl_->threads;
}

namespace {

light_rig make_light_rig(const scene& s, std::vector<float>& soa) {
  light_rig rig;
  rig.ambient = glm::vec3(s.ambient);
  if (s.sun && s.sun->power > 0.0f && glm::length(s.sun->direction) > 0.0f) {
    rig.has_sun = true;
    rig.sun_toward = -glm::normalize(s.sun->direction);
    rig.sun_radiance = s.sun->color * s.sun->power;
  }
  const std::size_t n = s.lights.size();
  soa.resize(n * 6);
  for (std::size_t i = 0; i < n; ++i) {
    const point_light& l = s.lights[i];
    soa[i] = l.position.x;
    soa[n + i] = l.position.y;
    soa[2 * n + i] = l.position.z;
    soa[3 * n + i] = l.color.r * l.power;
    soa[4 * n + i] = l.color.g * l.power;
    soa[5 * n + i] = l.color.b * l.power;
  }
  rig.point_count = int(n);
  rig.px = soa.data();
  rig.py = rig.px + n;
  rig.pz = rig.py + n;
  rig.pr = rig.pz + n;
  rig.pg = rig.pr + n;
  rig.pb = rig.pg + n;
  return rig;
}

inline void snap(const glm::vec4& clip, const viewport& vp, std::int32_t& sx, std::int32_t& sy,
                 float& inv_w) {
  detail::snap_vertex(clip, vp.snap_x, vp.snap_y, sx, sy, inv_w);
}

// Whether any pixel centre of the screen can lie in the snapped bounds; if
// so, the range of tiles they touch.
inline bool tile_range(const std::int32_t* x, const std::int32_t* y, const viewport& vp, int& tx0, int& ty0,
                       int& tx1, int& ty1) {
  const int one = detail::subpixel_one, half = one / 2;
  const std::int64_t min_x = std::min({x[0], x[1], x[2]}), max_x = std::max({x[0], x[1], x[2]});
  const std::int64_t min_y = std::min({y[0], y[1], y[2]}), max_y = std::max({y[0], y[1], y[2]});
  const int px0 = std::max<int>(0, int((min_x - half + one - 1) >> detail::subpixel_bits));
  const int py0 = std::max<int>(0, int((min_y - half + one - 1) >> detail::subpixel_bits));
  const int px1 = std::min<int>(vp.width - 1, int((max_x - half) >> detail::subpixel_bits));
  const int py1 = std::min<int>(vp.height - 1, int((max_y - half) >> detail::subpixel_bits));
  if (px0 > px1 || py0 > py1) return false;
  tx0 = px0 / detail::tile_size;
  ty0 = py0 / detail::tile_size;
  tx1 = px1 / detail::tile_size;
  ty1 = py1 / detail::tile_size;
  return true;
}

// Sets up one triangle from snapped vertices and bins it. `light[k]` points
// at vertex k's front (0..2) and back (3..5) light.
// Inlined into both callers: most triangles of a dense mesh are rejected
// within a few instructions, and a call would put the coordinates through memory.
// The base colour is only looked up for triangles that are kept.
[[gnu::always_inline]] inline void emit_triangle(chunk& c, const viewport& vp, const std::int32_t (&x)[3],
                                                 const std::int32_t (&y)[3], const float (&inv_w)[3],
                                                 const float* const (&light)[3], const model_work& w,
                                                 std::uint32_t triangle, bool cull, std::uint32_t id) {
  // Most triangles of a dense mesh far away cover no pixel centre: that test first.
  int tx0, ty0, tx1, ty1;
  if (!tile_range(x, y, vp, tx0, ty0, tx1, ty1)) return;
  const std::int64_t area = (std::int64_t(x[1]) - x[0]) * (std::int64_t(y[2]) - y[0]) -
                            (std::int64_t(y[1]) - y[0]) * (std::int64_t(x[2]) - x[0]);
  if (area == 0) return;
  // Counter-clockwise in y-up device coordinates is clockwise in y-down window
  // coordinates, where the area above is then negative: that is the front.
  const bool front = area < 0;
  if (cull && !front) return;
  const mesh& m = *w.model->mesh;
  const glm::vec3 base = w.model->color * m.materials[m.triangle_material[triangle]];
  shaded_triangle t;
  // Wind every triangle the same way (positive area) for the edge functions.
  static constexpr int order_front[3] = {0, 2, 1};
  static constexpr int order_back[3] = {0, 1, 2};
  const int* order = front ? order_front : order_back;
  const int side = front ? 0 : 3;
  for (int k = 0; k < 3; ++k) {
    const int v = order[k];
    t.x[k] = x[v];
    t.y[k] = y[v];
    t.inv_w[k] = inv_w[v];
    t.r[k] = std::clamp(base.r * light[v][side], 0.0f, 1.0f);
    t.g[k] = std::clamp(base.g * light[v][side + 1], 0.0f, 1.0f);
    t.b[k] = std::clamp(base.b * light[v][side + 2], 0.0f, 1.0f);
  }
  t.id = id;
  const auto index = std::uint32_t(c.triangles.size());
  c.triangles.push_back(t);
  c.bins.add(index, tx0, ty0, tx1, ty1, vp.tiles_x);
  ++c.drawn;
}

void setup_chunk(chunk& c, const model_work& w, const detail::vertex_hot* hot,
                 const detail::vertex_cold* cold, const viewport& vp) {
  c.triangles.clear();
  c.bins.clear();
  c.drawn = 0;
  const mesh& m = *w.model->mesh;
  const bool cull = w.model->backface_cull;
  const std::uint32_t id = w.model->id;
  for (std::uint32_t t = c.first_triangle; t < c.end_triangle; ++t) {
    const std::uint32_t* idx = &m.indices[std::size_t(t) * 3];
    const detail::vertex_hot* v[3] = {&hot[idx[0]], &hot[idx[1]], &hot[idx[2]]};
    if (v[0]->outcode & v[1]->outcode & v[2]->outcode & detail::frustum_planes) continue;
    const std::uint32_t crossing = (v[0]->outcode | v[1]->outcode | v[2]->outcode) & detail::clipping_planes;
    if (!crossing) {
      const std::int32_t x[3] = {v[0]->sx, v[1]->sx, v[2]->sx};
      const std::int32_t y[3] = {v[0]->sy, v[1]->sy, v[2]->sy};
      const float iw[3] = {v[0]->inv_w, v[1]->inv_w, v[2]->inv_w};
      // Addresses only: the light is read once the triangle proves visible.
      const float* const light[3] = {cold[idx[0]].light, cold[idx[1]].light, cold[idx[2]].light};
      emit_triangle(c, vp, x, y, iw, light, w, t, cull, id);
      continue;
    }
    clip_vertex in[3];
    for (int k = 0; k < 3; ++k) {
      const detail::vertex_cold& vc = cold[idx[k]];
      in[k].pos = vc.clip;
      std::copy(std::begin(vc.light), std::end(vc.light), in[k].attr.begin());
    }
    clip_vertex poly[detail::max_clipped_vertices];
    const int n = detail::clip_triangle(in, crossing, vp.bounds, poly);
    if (n < 3) continue;
    std::int32_t px[detail::max_clipped_vertices], py[detail::max_clipped_vertices];
    float piw[detail::max_clipped_vertices];
    for (int k = 0; k < n; ++k) snap(poly[k].pos, vp, px[k], py[k], piw[k]);
    // A fan keeps the polygon's winding in every triangle.
    for (int k = 1; k + 1 < n; ++k) {
      const std::int32_t x[3] = {px[0], px[k], px[k + 1]};
      const std::int32_t y[3] = {py[0], py[k], py[k + 1]};
      const float iw[3] = {piw[0], piw[k], piw[k + 1]};
      const float* const light[3] = {poly[0].attr.data(), poly[k].attr.data(), poly[k + 1].attr.data()};
      emit_triangle(c, vp, x, y, iw, light, w, t, cull, id);
    }
  }
  c.bins.sort(std::size_t(vp.tiles_x) * std::size_t(vp.tiles_y));
}

// A model is culled when all eight corners of its box lie outside one plane.
bool outside_frustum(const mesh& m, const glm::mat4& mvp, const detail::clip_bounds& b) {
  if (m.bounds.empty()) return true;
  std::uint32_t all = ~0u;
  for (int i = 0; i < 8; ++i) {
    const glm::vec3 p((i & 1) ? m.bounds.max.x : m.bounds.min.x, (i & 2) ? m.bounds.max.y : m.bounds.min.y,
                      (i & 4) ? m.bounds.max.z : m.bounds.min.z);
    all &= detail::outcode(mvp * glm::vec4(p, 1.0f), b);
  }
  return (all & detail::frustum_planes) != 0;
}

// Sprites: upright quads, built and set up on one thread (they are few).
void setup_sprites(const scene& s, const camera& cam, const glm::mat4& view_proj, const light_rig& rig,
                   const viewport& vp, render_context::impl& ctx) {
  ctx.sprite_triangles.clear();
  ctx.sprite_bins.clear();
  const glm::vec3 eye = cam.position;
  for (const sprite_instance& sp : s.sprites) {
    if (!sp.texture || sp.texture->width <= 0 || sp.texture->height <= 0) continue;
    glm::vec3 facing;
    if (sp.billboard) {
      facing = glm::vec3(eye.x - sp.position.x, 0.0f, eye.z - sp.position.z);
      if (glm::dot(facing, facing) < 1e-12f) {
        const glm::dvec3 f = camera_forward(cam);
        facing = -glm::vec3(float(f.x), 0.0f, float(f.z));
      }
      if (glm::dot(facing, facing) < 1e-12f) facing = glm::vec3(0, 0, 1);
      facing = glm::normalize(facing);
    } else {
      const float yaw = glm::radians(sp.yaw);
      facing = glm::vec3(std::sin(yaw), 0.0f, std::cos(yaw));
    }
    const glm::vec3 right = glm::normalize(glm::cross(glm::vec3(0, 1, 0), facing));
    const glm::vec3 half_w = right * (sp.size.x * 0.5f);
    const glm::vec3 up(0.0f, sp.size.y, 0.0f);
    // Corners: bottom-left, bottom-right, top-right, top-left; (u, v) with
    // (0, 0) at the image's top-left.
    const glm::vec3 corner[4] = {sp.position - half_w, sp.position + half_w, sp.position + half_w + up,
                                 sp.position - half_w + up};
    const float uv[4][2] = {{0, 1}, {1, 1}, {1, 0}, {0, 0}};
    // The sprite's light: evaluated at its centre, the normal toward the camera, C = 1.
    const glm::vec3 centre = sp.position + up * 0.5f;
    glm::vec3 n = eye - centre;
    n = glm::dot(n, n) > 0.0f ? glm::normalize(n) : facing;
    const glm::vec3 light = glm::clamp(light_vertex(rig, centre, n).front, 0.0f, 1.0f);
    static constexpr int quad[2][3] = {{0, 1, 2}, {0, 2, 3}};
    for (const auto& tri : quad) {
      clip_vertex in[3];
      std::uint32_t codes_and = ~0u, codes_or = 0;
      for (int k = 0; k < 3; ++k) {
        in[k].pos = view_proj * glm::vec4(corner[tri[k]], 1.0f);
        in[k].attr = {uv[tri[k]][0], uv[tri[k]][1], 0, 0, 0, 0};
        const std::uint32_t code = detail::outcode(in[k].pos, vp.bounds);
        codes_and &= code;
        codes_or |= code;
      }
      if (codes_and & detail::frustum_planes) continue;
      clip_vertex poly[detail::max_clipped_vertices];
      int n_poly = 3;
      if (codes_or & detail::clipping_planes) {
        n_poly = detail::clip_triangle(in, codes_or & detail::clipping_planes, vp.bounds, poly);
      } else {
        for (int k = 0; k < 3; ++k) poly[k] = in[k];
      }
      for (int k = 1; k + 1 < n_poly; ++k) {
        const clip_vertex* v[3] = {&poly[0], &poly[k], &poly[k + 1]};
        textured_triangle t;
        for (int j = 0; j < 3; ++j) {
          snap(v[j]->pos, vp, t.x[j], t.y[j], t.inv_w[j]);
          t.u[j] = v[j]->attr[0];
          t.v[j] = v[j]->attr[1];
        }
        const std::int64_t area = (std::int64_t(t.x[1]) - t.x[0]) * (std::int64_t(t.y[2]) - t.y[0]) -
                                  (std::int64_t(t.y[1]) - t.y[0]) * (std::int64_t(t.x[2]) - t.x[0]);
        if (area == 0) continue;
        if (area < 0) {  // seen from both sides: wind it positive
          std::swap(t.x[1], t.x[2]);
          std::swap(t.y[1], t.y[2]);
          std::swap(t.inv_w[1], t.inv_w[2]);
          std::swap(t.u[1], t.u[2]);
          std::swap(t.v[1], t.v[2]);
        }
        int tx0, ty0, tx1, ty1;
        if (!tile_range(t.x, t.y, vp, tx0, ty0, tx1, ty1)) continue;
        t.light[0] = light.r;
        t.light[1] = light.g;
        t.light[2] = light.b;
        t.texture = sp.texture.get();
        t.id = sp.id;
        const auto index = std::uint32_t(ctx.sprite_triangles.size());
        ctx.sprite_triangles.push_back(t);
        ctx.sprite_bins.add(index, tx0, ty0, tx1, ty1, vp.tiles_x);
      }
    }
  }
  ctx.sprite_bins.sort(std::size_t(vp.tiles_x) * std::size_t(vp.tiles_y));
}

// ROOMCAST_COARSE_DEPTH=0 turns the coarse depth test off (for comparisons).
bool coarse_depth_enabled() {
  static const bool enabled = [] {
    const char* v = std::getenv("ROOMCAST_COARSE_DEPTH");
    return !(v && std::strcmp(v, "0") == 0);
  }();
  return enabled;
}

std::uint32_t pack_color(const glm::vec3& c) {
  auto ch = [](float v) { return std::uint32_t(std::clamp(v * 255.0f + 0.5f, 0.0f, 255.0f)); };
  return ch(c.r) | ch(c.g) << 8 | ch(c.b) << 16 | 0xff000000u;
}

}  // namespace

frame_stats render_frame(const scene& s, const camera& cam_in, frame_target target, render_context& context) {
  const auto t0 = std::chrono::steady_clock::now();
  frame_stats stats;
  render_context::impl& ctx = context.get();
  image& out = *target.color;
  if (out.width <= 0 || out.height <= 0) return stats;
  const camera cam = clamped(cam_in);

  viewport vp;
  vp.width = out.width;
  vp.height = out.height;
  vp.tiles_x = (vp.width + detail::tile_size - 1) / detail::tile_size;
  vp.tiles_y = (vp.height + detail::tile_size - 1) / detail::tile_size;
  // Guard band: snapped coordinates stay within +-2^14 pixels of the centre,
  // which keeps edge functions exact in 64 bits.
  constexpr float guard_pixels = 8192.0f;
  vp.bounds = {float(near_plane), float(far_plane), guard_pixels / (0.5f * float(vp.width)),
               guard_pixels / (0.5f * float(vp.height))};
  vp.snap_x = 0.5f * float(vp.width) * float(detail::subpixel_one);
  vp.snap_y = 0.5f * float(vp.height) * float(detail::subpixel_one);

  detail::frame_buffers fb;
  fb.width = vp.width;
  fb.height = vp.height;
  fb.stride = (vp.width + detail::block_size - 1) & ~(detail::block_size - 1);
  fb.padded_height = (vp.height + detail::block_size - 1) & ~(detail::block_size - 1);
  const std::size_t padded = std::size_t(fb.stride) * std::size_t(fb.padded_height);
  ctx.color.resize(padded);
  ctx.depth.resize(padded);
  fb.color = ctx.color.data();
  fb.depth = ctx.depth.data();
  if (coarse_depth_enabled()) {
    fb.block_stride = fb.stride / detail::block_size;
    ctx.block_depth.resize(std::size_t(fb.block_stride) * std::size_t(fb.padded_height / detail::block_size));
    fb.block_depth = ctx.block_depth.data();
  }
  if (target.ids) {
    ctx.ids.resize(padded);
    fb.ids = ctx.ids.data();
  }

  const glm::dmat4 view_proj_d =
      projection_matrix(s.fov, double(vp.width) / double(vp.height)) * view_matrix(cam);
  const glm::mat4 view_proj(view_proj_d);
  const light_rig rig = make_light_rig(s, ctx.light_soa);

  // Models in view, their vertex ranges and their chunks of triangles.
  ctx.models.clear();
  std::size_t vertex_total = 0;
  for (const model_instance& m : s.models) {
    if (!m.mesh) continue;
    stats.triangles_submitted += m.mesh->triangle_count();
    const glm::dmat4 world = model_matrix(m);
    const glm::mat4 mvp(view_proj_d * world);
    if (outside_frustum(*m.mesh, mvp, vp.bounds)) {
      ++stats.models_culled;
      continue;
    }
    ctx.models.push_back({&m, vertex_total, mvp, glm::mat4(world), glm::mat3(normal_matrix(world))});
    vertex_total += m.mesh->vertex_count();
  }
  ctx.hot.resize(vertex_total);
  ctx.cold.resize(vertex_total);
  ctx.chunk_count = 0;
  for (std::size_t i = 0; i < ctx.models.size(); ++i) {
    const std::size_t tris = ctx.models[i].model->mesh->triangle_count();
    for (std::size_t first = 0; first < tris; first += triangles_per_chunk) {
      if (ctx.chunk_count == ctx.chunks.size()) ctx.chunks.emplace_back();
      chunk& c = ctx.chunks[ctx.chunk_count++];
      c.model = std::uint32_t(i);
      c.first_triangle = std::uint32_t(first);
      c.end_triangle = std::uint32_t(std::min(tris, first + triangles_per_chunk));
    }
  }

  const std::size_t tile_count = std::size_t(vp.tiles_x) * std::size_t(vp.tiles_y);
  auto since = [](std::chrono::steady_clock::time_point t) {
    return std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t).count();
  };
  std::chrono::steady_clock::time_point t_stage;
  ctx.arena.execute([&] {
    // Vertex stage: every vertex of every visible model, once.
    tbb::parallel_for(std::size_t(0), ctx.models.size(), [&](std::size_t mi) {
      const model_work& w = ctx.models[mi];
      const std::size_t n = w.model->mesh->vertex_count();
      detail::vertex_job job;
      job.positions = w.model->mesh->positions.data();
      job.normals = w.model->mesh->normals.data();
      std::memcpy(job.mvp, glm::value_ptr(w.mvp), sizeof job.mvp);
      std::memcpy(job.world, glm::value_ptr(w.world), sizeof job.world);
      std::memcpy(job.normal, glm::value_ptr(w.normal), sizeof job.normal);
      job.rig = &rig;
      job.bounds = vp.bounds;
      job.snap_x = vp.snap_x;
      job.snap_y = vp.snap_y;
      job.hot = ctx.hot.data() + w.first_vertex;
      job.cold = ctx.cold.data() + w.first_vertex;
      tbb::parallel_for(tbb::blocked_range<std::size_t>(0, n, vertices_per_task),
                        [&](const tbb::blocked_range<std::size_t>& r) {
                          detail::transform_vertices(job, r.begin(), r.end());
                        });
    });
    stats.vertex_ms = since(t0);
    t_stage = std::chrono::steady_clock::now();
    // Triangle setup and binning, chunk by chunk.
    tbb::parallel_for(std::size_t(0), ctx.chunk_count, [&](std::size_t ci) {
      chunk& c = ctx.chunks[ci];
      const model_work& w = ctx.models[c.model];
      setup_chunk(c, w, ctx.hot.data() + w.first_vertex, ctx.cold.data() + w.first_vertex, vp);
    });
  });
  setup_sprites(s, cam, view_proj, rig, vp, ctx);
  stats.setup_ms = since(t_stage);
  t_stage = std::chrono::steady_clock::now();

  const std::uint32_t background = pack_color(s.background);
  const float far_inv_w = float(1.0 / far_plane);
  ctx.arena.execute([&] {
    // Tiles: each owns its pixels; within a tile, triangles go in draw order.
    tbb::parallel_for(std::size_t(0), tile_count, [&](std::size_t ti) {
      const int tx = int(ti % std::size_t(vp.tiles_x)), ty = int(ti / std::size_t(vp.tiles_x));
      const detail::pixel_rect rect{tx * detail::tile_size, ty * detail::tile_size,
                                    std::min(vp.width, (tx + 1) * detail::tile_size),
                                    std::min(vp.height, (ty + 1) * detail::tile_size)};
      detail::clear_tile(fb, rect, background, far_inv_w);
      for (std::size_t ci = 0; ci < ctx.chunk_count; ++ci) {
        const chunk& c = ctx.chunks[ci];
        const auto [first, last] = c.bins.of_tile(ti);
        for (const std::uint32_t* e = first; e != last; ++e) detail::raster_shaded(fb, rect, c.triangles[*e]);
      }
      const auto [first, last] = ctx.sprite_bins.of_tile(ti);
      for (const std::uint32_t* e = first; e != last; ++e)
        detail::raster_textured(fb, rect, ctx.sprite_triangles[*e]);
    });
    // Out of the padded buffers into the caller's image (and ids).
    tbb::parallel_for(0, vp.height, [&](int y) {
      std::memcpy(out.pixel(0, y), fb.color + std::size_t(y) * fb.stride, std::size_t(vp.width) * 4);
    });
  });
  if (target.ids) {
    target.ids->resize(out.pixel_count());
    for (int y = 0; y < vp.height; ++y)
      std::memcpy(target.ids->data() + std::size_t(y) * vp.width, fb.ids + std::size_t(y) * fb.stride,
                  std::size_t(vp.width) * 4);
  }
  stats.raster_ms = since(t_stage);
  for (std::size_t ci = 0; ci < ctx.chunk_count; ++ci) stats.triangles_drawn += ctx.chunks[ci].drawn;
  stats.triangles_drawn += ctx.sprite_triangles.size();
  stats.ms = since(t0);
  return stats;
}

}  // namespace roomcast::render
