#include "renderer/rasterizer.hpp"

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <cstring>
#include <limits>
#include <utility>

#include <oneapi/tbb/blocked_range.h>
#include <oneapi/tbb/parallel_for.h>
#include <oneapi/tbb/task_arena.h>
#include <glm/gtc/type_ptr.hpp>
#include <glm/matrix.hpp>

#include "renderer/clipper.hpp"
#include "renderer/lighting.hpp"
#include "renderer/raster_types.hpp"
#include "renderer/shadow_maps.hpp"
#include "renderer/shadow_pass.hpp"
#include "renderer/sprite_setup.hpp"
#include "renderer/tile_raster.hpp"
#include "renderer/transform.hpp"
#include "renderer/triangle_setup.hpp"
#include "renderer/vertex_stage.hpp"

namespace roomcast::render {
namespace {

using detail::clip_vertex;
using detail::mapped_triangle;
using detail::placement;
using detail::shaded_triangle;
using detail::tile_bins;
using detail::viewport;

// ThreadSanitizer cannot see how libtbb, which is not instrumented, hands tasks
// and their memory between threads (its arenas come from tbbmalloc, which
// recycles memory unseen), and takes the work of every frame for races: in a
// build with it, frames run on the calling thread alone, without libtbb.
#if defined(__SANITIZE_THREAD__)
constexpr bool frames_on_one_thread = true;
#else
constexpr bool frames_on_one_thread = false;
#endif

// f() in the context's arena (directly, on one thread).
template <class Arena, class F>
void in_arena(Arena& arena, F&& f) {
  if constexpr (frames_on_one_thread)
    f();
  else
    arena.execute(f);
}

// f(i) for every i in [first, last), in parallel (in order, on one thread).
template <class Index, class F>
void for_each_index(Index first, Index last, F&& f) {
  if constexpr (frames_on_one_thread) {
    for (Index i = first; i < last; ++i) f(i);
  } else {
    tbb::parallel_for(first, last, f);
  }
}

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
  // Shadowed: a triangle some light reaches in part is drawn white with a
  // shadow ref for its id and lit by the shading pass; the others are lit
  // by their corners, less the lights the maps say cannot reach them.
  bool deferred;
  std::size_t model_index;  // in the scene's models
};

// What triangle set-up needs of a shadowed frame's maps.
struct shadow_frame {
  const shadow_maps* maps = nullptr;  // null: every receiving triangle goes to the shading pass
  std::size_t lights = 0;             // the point lights, then the sun
  const float* radiance = nullptr;    // per light, colour x power (r, g, b)
  const float* factors = nullptr;     // the frame's, per vertex (vertex_job::factors)
};

// A receiving triangle as the maps see it, per side (front, back): `sure`
// when every light reaches all of that side or none of it; `light` is then
// each corner's light as in vertex_cold, less the lights that reach none of
// it, and not clamped (docs/rendering.md "Shadows": the clamp comes after
// interpolation).
struct shadow_verdict {
  bool sure[2] = {false, false};
  float light[3][6];
};

// A bin entry with this bit names a triangle of chunk::mapped, without it
// one of chunk::triangles: both kinds share the bins so that a tile draws
// them in the model's triangle order.
constexpr std::uint32_t mapped_bit = 0x80000000u;

// A run of one model's triangles, set up by one task, binned by tile.
struct chunk {
  std::uint32_t index;  // its place in the frame's chunks (shadow refs name it)
  std::uint32_t model;  // index into model_work
  std::uint32_t first_triangle, end_triangle;
  std::vector<shaded_triangle> triangles;
  std::vector<mapped_triangle> mapped;  // textured ones
  tile_bins bins;
  std::uint64_t drawn = 0;
};

}  // namespace

struct render_context::impl {
  int threads;
  render_options options;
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
  std::vector<float> radiance;  // per light, the sun last (shadow_frame)
  std::vector<float> factors;   // vertex_job::factors of a shadowed frame
  shadow_frame shadow;
  detail::sprite_triangles sprites;
  std::vector<detail::shadow_chunk> shadow_chunks;

  impl(int t, render_options o)
      : threads(std::max(1, t)), options(o), arena(frames_on_one_thread ? 1 : threads) {}
};

render_context::render_context(int threads, render_options options)
    : impl_(std::make_unique<impl>(threads, options)) {}
render_context::~render_context() = default;
int render_context::threads() const {
  return impl_->threads;
}
const render_options& render_context::options() const {
  return impl_->options;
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

// Sets up one triangle from snapped vertices and bins it. `light[k]` points
// at vertex k's front (0..2) and back (3..5) light, `uv[k]` at its (u, v)
// (read only when the mesh has a texture: `Textured`); with `coloured` the
// light is already the clamped colour (a clipped triangle's, see setup_triangles).
// Inlined into both callers: most triangles of a dense mesh are rejected
// within a few instructions, and a call would put the coordinates through memory.
// The base colour is only looked up for triangles that are kept.
template <bool Textured, class Verdict>
[[gnu::always_inline]] inline void emit_triangle(chunk& c, const viewport& vp, const std::int32_t (&x)[3],
                                                 const std::int32_t (&y)[3], const float (&inv_w)[3],
                                                 const float* const (&corner_light)[3],
                                                 const float* const (&uv)[3], const model_work& w,
                                                 std::uint32_t triangle, bool cull, std::uint32_t id,
                                                 bool coloured, Verdict&& verdict_of) {
  placement p;
  if (!detail::place_triangle(x, y, vp, p)) return;
  if (cull && !p.front) return;
  // A deferred model's triangle is judged once it proves visible; a clipped
  // one's corners (`coloured`) already hold the verdict's light.
  const shadow_verdict* verdict = verdict_of();
  const bool own = verdict && !coloured;
  const float* const light[3] = {own ? verdict->light[0] : corner_light[0],
                                 own ? verdict->light[1] : corner_light[1],
                                 own ? verdict->light[2] : corner_light[2]};
  const mesh& m = *w.model->mesh;
  const std::uint32_t material = m.triangle_material[triangle];
  // clamp(1 x c) is c for a colour already in [0, 1].
  const glm::vec3 base = coloured ? glm::vec3(1.0f) : w.model->color * m.materials[material];
  shaded_triangle t;
  const int side = p.front ? 0 : 3;
  // A sure side of a shadowed triangle keeps its sums unclamped: the tile
  // kernels clamp per pixel.
  const bool sure = verdict && verdict->sure[p.front ? 0 : 1];
  const float lo = sure ? -std::numeric_limits<float>::infinity() : 0.0f;
  const float hi = sure ? std::numeric_limits<float>::infinity() : 1.0f;
  for (int k = 0; k < 3; ++k) {
    const int v = p.order[k];
    t.x[k] = x[v];
    t.y[k] = y[v];
    t.inv_w[k] = inv_w[v];
    t.r[k] = std::clamp(base.r * light[v][side], lo, hi);
    t.g[k] = std::clamp(base.g * light[v][side + 1], lo, hi);
    t.b[k] = std::clamp(base.b * light[v][side + 2], lo, hi);
  }
  t.id = id;
  if (w.deferred && !sure) {
    // White, so that the pixel keeps the texel alone for the shading pass.
    std::fill(std::begin(t.r), std::end(t.r), 1.0f);
    std::fill(std::begin(t.g), std::end(t.g), 1.0f);
    std::fill(std::begin(t.b), std::end(t.b), 1.0f);
    t.id = detail::shadow_ref(c.index, triangle - c.first_triangle);
  }
  ++c.drawn;
  if constexpr (Textured) {
    const texture* tex = m.material_textures[material].get();
    if (w.model->texture_override && m.has_uv(triangle)) tex = w.model->texture_override.get();
    if (tex) {
      mapped_triangle mt;
      mt.shade = t;
      for (int k = 0; k < 3; ++k) {
        mt.u[k] = uv[p.order[k]][0];
        mt.v[k] = uv[p.order[k]][1];
      }
      mt.texture = tex;
      const auto index = std::uint32_t(c.mapped.size()) | mapped_bit;
      c.mapped.push_back(mt);
      c.bins.add(index, p, vp.tiles_x);
      return;
    }
  }
  detail::keep_triangle(c.triangles, c.bins, t, p, vp);
}

// Set-up of a chunk's triangles; `Textured` when the mesh has a texture, so
// that untextured meshes run the code they ran before textures existed.
// The verdict of the maps on receiving triangle `t` (corners `idx`) of a
// deferred model; false when they have none for it.
bool judge(const shadow_frame& sf, const model_work& w, std::uint32_t t, const std::uint32_t* idx,
           const detail::vertex_cold* cold, const float* factors, shadow_verdict& out) {
  const shadow_maps::coverage* cover = sf.maps->coverage_of(w.model_index, w.model->mesh.get(), t);
  if (!cover) return false;
  const float* f[3] = {factors + idx[0] * sf.lights, factors + idx[1] * sf.lights,
                       factors + idx[2] * sf.lights};
  out.sure[0] = out.sure[1] = true;
  for (int k = 0; k < 3; ++k) std::memcpy(out.light[k], cold[idx[k]].light, sizeof out.light[k]);
  for (std::size_t l = 0; l < sf.lights; ++l) {
    if (cover[l] == shadow_maps::coverage::lit) continue;
    const bool front = f[0][l] > 0.0f || f[1][l] > 0.0f || f[2][l] > 0.0f;
    const bool back = f[0][l] < 0.0f || f[1][l] < 0.0f || f[2][l] < 0.0f;
    if (cover[l] == shadow_maps::coverage::mixed) {
      out.sure[0] = out.sure[0] && !front;
      out.sure[1] = out.sure[1] && !back;
      continue;
    }
    const float* r = sf.radiance + 3 * l;
    for (int k = 0; k < 3; ++k) {
      const float in_front = std::max(f[k][l], 0.0f), behind = std::max(-f[k][l], 0.0f);
      for (int ch = 0; ch < 3; ++ch) {
        out.light[k][ch] -= r[ch] * in_front;
        out.light[k][3 + ch] -= r[ch] * behind;
      }
    }
  }
  return out.sure[0] || out.sure[1];
}

template <bool Textured>
void setup_triangles(chunk& c, const model_work& w, const detail::vertex_hot* hot,
                     const detail::vertex_cold* cold, const viewport& vp, const shadow_frame& sf) {
  const mesh& m = *w.model->mesh;
  const bool cull = w.model->backface_cull;
  const std::uint32_t id = w.model->id;
  const float* const no_uv[3] = {nullptr, nullptr, nullptr};
  const bool judged = w.deferred && sf.maps;
  const float* factors = judged ? sf.factors + w.first_vertex * sf.lights : nullptr;
  shadow_verdict verdict;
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
      const auto verdict_of = [&]() __attribute__((always_inline))->const shadow_verdict* {
        return judged && judge(sf, w, t, idx, cold, factors, verdict) ? &verdict : nullptr;
      };
      if constexpr (Textured) {
        const float* const uv[3] = {&m.uvs[idx[0]].x, &m.uvs[idx[1]].x, &m.uvs[idx[2]].x};
        emit_triangle<true>(c, vp, x, y, iw, light, uv, w, t, cull, id, false, verdict_of);
      } else {
        emit_triangle<false>(c, vp, x, y, iw, light, no_uv, w, t, cull, id, false, verdict_of);
      }
      continue;
    }
    const bool sure = judged && judge(sf, w, t, idx, cold, factors, verdict);
    // Colours are clamped at the vertices, then clipped (as in OpenGL): a
    // vertex lit beyond 1 must not brighten the points clipping makes. A
    // sure side of a shadowed triangle is clipped unclamped instead.
    clip_vertex in[3];
    const glm::vec3 base = w.model->color * m.materials[m.triangle_material[t]];
    for (int k = 0; k < 3; ++k) {
      const detail::vertex_cold& vc = cold[idx[k]];
      in[k].pos = vc.clip;
      for (int side = 0; side < 6; side += 3) {
        const bool keep = sure && verdict.sure[side / 3];
        for (int ch = 0; ch < 3; ++ch) {
          const float lit = base[ch] * (keep ? verdict.light[k][side + ch] : vc.light[side + ch]);
          in[k].attr[std::size_t(side + ch)] = keep ? lit : std::clamp(lit, 0.0f, 1.0f);
        }
      }
      if constexpr (Textured) {
        in[k].attr[6] = m.uvs[idx[k]].x;
        in[k].attr[7] = m.uvs[idx[k]].y;
      }
    }
    detail::clip_and_emit(
        in, crossing, vp, [&](const auto& x, const auto& y, const auto& iw, const auto& attr) {
          const float* const uv[3] = {attr[0] + 6, attr[1] + 6, attr[2] + 6};
          emit_triangle<Textured>(c, vp, x, y, iw, attr, uv, w, t, cull, id,
                                  /*coloured=*/true,
                                  [&]() -> const shadow_verdict* { return sure ? &verdict : nullptr; });
        });
  }
}

void setup_chunk(chunk& c, const model_work& w, const detail::vertex_hot* hot,
                 const detail::vertex_cold* cold, const viewport& vp, const shadow_frame& sf) {
  c.triangles.clear();
  c.mapped.clear();
  c.bins.clear();
  c.drawn = 0;
  // A mesh with a texture always has its (u, v), one per vertex; one
  // without any draws an override untextured.
  const mesh& m = *w.model->mesh;
  if ((m.textured() || w.model->texture_override) && m.uvs.size() == m.positions.size())
    setup_triangles<true>(c, w, hot, cold, vp, sf);
  else
    setup_triangles<false>(c, w, hot, cold, vp, sf);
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

std::uint32_t pack_color(const glm::vec3& c) {
  auto ch = [](float v) { return std::uint32_t(std::clamp(v * 255.0f + 0.5f, 0.0f, 255.0f)); };
  return ch(c.r) | ch(c.g) << 8 | ch(c.b) << 16 | 0xff000000u;
}

double ms_since(std::chrono::steady_clock::time_point t) {
  return std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t).count();
}

// The frame's padded buffers, in the context's memory; the id buffer only
// when the caller wants ids, the coarse depth only when the options ask for it.
detail::frame_buffers frame_buffers_for(const viewport& vp, bool with_ids, render_context::impl& ctx) {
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
  if (ctx.options.coarse_depth) {
    fb.block_stride = fb.stride / detail::block_size;
    ctx.block_depth.resize(std::size_t(fb.block_stride) * std::size_t(fb.padded_height / detail::block_size));
    fb.block_depth = ctx.block_depth.data();
  }
  if (with_ids) {
    ctx.ids.resize(padded);
    fb.ids = ctx.ids.data();
  }
  return fb;
}

// The models in view, their vertex ranges and their chunks of triangles.
void plan_models(const scene& s, const glm::dmat4& view_proj, const viewport& vp, bool shadowed,
                 render_context::impl& ctx, frame_stats& stats) {
  ctx.models.clear();
  std::size_t vertex_total = 0;
  for (const model_instance& m : s.models) {
    if (!m.mesh || !m.drawn) continue;
    stats.triangles_submitted += m.mesh->triangle_count();
    const glm::dmat4 world = model_matrix(m);
    const glm::mat4 mvp(view_proj * world);
    if (outside_frustum(*m.mesh, mvp, vp.bounds)) {
      ++stats.models_culled;
      continue;
    }
    ctx.models.push_back({&m, vertex_total, mvp, glm::mat4(world), glm::mat3(normal_matrix(world)),
                          shadowed && m.receive_shadows, std::size_t(&m - s.models.data())});
    vertex_total += m.mesh->vertex_count();
  }
  ctx.hot.resize(vertex_total);
  ctx.cold.resize(vertex_total);
  ctx.chunk_count = 0;
  for (std::size_t i = 0; i < ctx.models.size(); ++i) {
    const std::size_t tris = ctx.models[i].model->mesh->triangle_count();
    for (std::size_t first = 0; first < tris; first += triangles_per_chunk) {
      if (ctx.chunk_count == ctx.chunks.size()) ctx.chunks.emplace_back();
      chunk& c = ctx.chunks[ctx.chunk_count];
      c.index = std::uint32_t(ctx.chunk_count++);
      c.model = std::uint32_t(i);
      c.first_triangle = std::uint32_t(first);
      c.end_triangle = std::uint32_t(std::min(tris, first + triangles_per_chunk));
    }
  }
}

// The frame's shadow_frame: the maps' verdicts are read when they are the
// maps of a scene with this one's lights (another scene's, see
// maps_for_frame, may have others); else every receiving triangle goes to
// the shading pass.
void prepare_verdicts(const scene& s, const light_rig& rig, const maps_for_frame& maps,
                      render_context::impl& ctx) {
  ctx.shadow = {};
  if (!maps.maps || maps.maps->light_count() != s.lights.size() || !ctx.options.shadow_shortcuts) return;
  const std::size_t n = s.lights.size();
  ctx.radiance.assign(3 * (n + 1), 0.0f);
  for (std::size_t i = 0; i < n; ++i) {
    ctx.radiance[3 * i] = rig.pr[i];
    ctx.radiance[3 * i + 1] = rig.pg[i];
    ctx.radiance[3 * i + 2] = rig.pb[i];
  }
  if (rig.has_sun) {
    ctx.radiance[3 * n] = rig.sun_radiance.r;
    ctx.radiance[3 * n + 1] = rig.sun_radiance.g;
    ctx.radiance[3 * n + 2] = rig.sun_radiance.b;
  }
  ctx.factors.resize(ctx.hot.size() * (n + 1));
  ctx.shadow = {maps.maps.get(), n + 1, ctx.radiance.data(), ctx.factors.data()};
}

// Vertex stage: every vertex of every visible model, once. Runs in the arena.
void transform_models(const light_rig& rig, const viewport& vp, render_context::impl& ctx) {
  for_each_index(std::size_t(0), ctx.models.size(), [&](std::size_t mi) {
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
    if (w.deferred && ctx.shadow.maps) job.factors = ctx.factors.data() + w.first_vertex * ctx.shadow.lights;
    if constexpr (frames_on_one_thread) {
      detail::transform_vertices(job, 0, n);
    } else {
      tbb::parallel_for(tbb::blocked_range<std::size_t>(0, n, vertices_per_task),
                        [&](const tbb::blocked_range<std::size_t>& r) {
                          detail::transform_vertices(job, r.begin(), r.end());
                        });
    }
  });
}

// Triangle setup and binning, chunk by chunk. Runs in the arena.
void setup_chunks(const viewport& vp, render_context::impl& ctx) {
  for_each_index(std::size_t(0), ctx.chunk_count, [&](std::size_t ci) {
    chunk& c = ctx.chunks[ci];
    const model_work& w = ctx.models[c.model];
    setup_chunk(c, w, ctx.hot.data() + w.first_vertex, ctx.cold.data() + w.first_vertex, vp, ctx.shadow);
  });
}

// Tiles: each owns its pixels; within a tile, triangles go in draw order.
// Runs in the arena.
void raster_tiles(const scene& s, const viewport& vp, const detail::frame_buffers& fb,
                  const render_context::impl& ctx) {
  const std::uint32_t background = pack_color(s.background);
  const float far_inv_w = float(1.0 / far_plane);
  const std::size_t tile_count = std::size_t(vp.tiles_x) * std::size_t(vp.tiles_y);
  for_each_index(std::size_t(0), tile_count, [&](std::size_t ti) {
    const int tx = int(ti % std::size_t(vp.tiles_x)), ty = int(ti / std::size_t(vp.tiles_x));
    const detail::pixel_rect rect{tx * detail::tile_size, ty * detail::tile_size,
                                  std::min(vp.width, (tx + 1) * detail::tile_size),
                                  std::min(vp.height, (ty + 1) * detail::tile_size)};
    detail::clear_tile(fb, rect, background, far_inv_w);
    for (std::size_t ci = 0; ci < ctx.chunk_count; ++ci) {
      const chunk& c = ctx.chunks[ci];
      const auto [first, last] = c.bins.of_tile(ti);
      for (const std::uint32_t* e = first; e != last; ++e) {
        if (*e & mapped_bit)
          detail::raster_mapped(fb, rect, c.mapped[*e & ~mapped_bit]);
        else
          detail::raster_shaded(fb, rect, c.triangles[*e]);
      }
    }
    const auto [first, last] = ctx.sprites.bins.of_tile(ti);
    for (const std::uint32_t* e = first; e != last; ++e)
      detail::raster_textured(fb, rect, ctx.sprites.triangles[*e]);
  });
}

// The eye rays through the pixel centres, from the inverse of the frame's
// view-projection: points of one depth in normalized device coordinates lie
// on a plane, affine in the pixel's position.
detail::pixel_rays rays_for(const camera& cam, const glm::dmat4& view_proj, const viewport& vp) {
  const glm::dmat4 inverse = glm::inverse(view_proj);
  const auto at = [&](double x, double y) {
    const glm::dvec4 ndc((x + 0.5) * 2.0 / vp.width - 1.0, 1.0 - (y + 0.5) * 2.0 / vp.height, 0.0, 1.0);
    const glm::dvec4 w = inverse * ndc;
    return glm::dvec3(w) / w.w;
  };
  const glm::dvec3 p00 = at(0, 0), p10 = at(1, 0), p01 = at(0, 1);
  const glm::dvec3 eye(cam.position);
  return {glm::vec3(eye), glm::vec3(p00 - eye), glm::vec3(p10 - p00), glm::vec3(p01 - p00)};
}

// The shading pass of a shadowed frame (docs/renderer.md "Shadows"), rows in
// parallel. Runs in the arena.
void shade_shadows(const scene& s, const maps_for_frame& maps, const detail::pixel_rays& rays,
                   const detail::frame_buffers& fb, render_context::impl& ctx) {
  ctx.shadow_chunks.clear();
  for (std::size_t ci = 0; ci < ctx.chunk_count; ++ci) {
    const chunk& c = ctx.chunks[ci];
    const model_work& w = ctx.models[c.model];
    const auto index = std::size_t(w.model - s.models.data());
    ctx.shadow_chunks.push_back({w.model, index, w.world, w.normal, c.first_triangle});
  }
  // Numbers frames for the shading pass's per-thread caches.
  static std::atomic<std::uint64_t> frames{0};
  const std::uint64_t frame = ++frames;
  constexpr int rows_per_task = 16;
  const int tasks = (fb.height + rows_per_task - 1) / rows_per_task;
  for_each_index(0, tasks, [&](int task) {
    detail::shade_shadowed_rows(s, *maps.maps, ctx.shadow_chunks, rays, fb, frame, task * rows_per_task,
                                std::min(fb.height, (task + 1) * rows_per_task),
                                ctx.options.shadow_shortcuts);
  });
}

// Out of the padded buffers into the caller's image, rows in parallel (in
// the arena), and ids.
void copy_out(const detail::frame_buffers& fb, const viewport& vp, frame_target target,
              render_context::impl& ctx) {
  in_arena(ctx.arena, [&] {
    for_each_index(0, vp.height, [&](int y) {
      std::memcpy(target.color->pixel(0, y), fb.color + std::size_t(y) * fb.stride,
                  std::size_t(vp.width) * 4);
    });
  });
  if (!target.ids) return;
  target.ids->resize(target.color->pixel_count());
  for (int y = 0; y < vp.height; ++y)
    std::memcpy(target.ids->data() + std::size_t(y) * vp.width, fb.ids + std::size_t(y) * fb.stride,
                std::size_t(vp.width) * 4);
}

}  // namespace

frame_stats render_frame(const scene& s, const camera& cam_in, frame_target target, render_context& context) {
  const auto t0 = std::chrono::steady_clock::now();
  frame_stats stats;
  render_context::impl& ctx = context.get();
  if (target.color->width <= 0 || target.color->height <= 0) return stats;
  const camera cam = clamped(cam_in);
  const viewport vp = detail::make_viewport(target.color->width, target.color->height);
  // Shadows need the id buffer: the tiles leave each pixel's triangle there.
  const bool shadowed = s.shadows && (!s.lights.empty() || s.sun);
  const detail::frame_buffers fb = frame_buffers_for(vp, target.ids != nullptr || shadowed, ctx);

  const glm::dmat4 view_proj_d =
      projection_matrix(s.fov, double(vp.width) / double(vp.height)) * view_matrix(cam);
  const glm::mat4 view_proj(view_proj_d);
  const light_rig rig = make_light_rig(s, ctx.light_soa);
  plan_models(s, view_proj_d, vp, shadowed, ctx, stats);
  // Shadow refs name at most shadow_ref_max_chunks chunks; a scene beyond
  // that (a billion triangles) is drawn without shadows.
  if (ctx.chunk_count > detail::shadow_ref_max_chunks)
    for (model_work& w : ctx.models) w.deferred = false;

  std::chrono::steady_clock::time_point t_stage;
  maps_for_frame maps;
  in_arena(ctx.arena, [&] {
    if (shadowed) {
      const auto t_build = std::chrono::steady_clock::now();
      maps = shadow_maps_of(s, !frames_on_one_thread);
      stats.shadow_build_ms = ms_since(t_build);
      stats.shadows_shown = maps.shown;
      std::copy(maps.shown_ms, maps.shown_ms + std::min(maps.shown, maps_for_frame::shown_kept),
                stats.shadows_shown_ms);
    }
    prepare_verdicts(s, rig, maps, ctx);
    transform_models(rig, vp, ctx);
    stats.vertex_ms = ms_since(t0);
    t_stage = std::chrono::steady_clock::now();
    setup_chunks(vp, ctx);
  });
  detail::setup_sprites(s.sprites, cam, view_proj, rig, vp, ctx.sprites);
  stats.setup_ms = ms_since(t_stage);

  t_stage = std::chrono::steady_clock::now();
  in_arena(ctx.arena, [&] {
    raster_tiles(s, vp, fb, ctx);
    if (!maps.maps) return;
    const auto t_shade = std::chrono::steady_clock::now();
    shade_shadows(s, maps, rays_for(cam, view_proj_d, vp), fb, ctx);
    stats.shade_ms = ms_since(t_shade);
  });
  copy_out(fb, vp, target, ctx);
  stats.raster_ms = ms_since(t_stage);
  for (std::size_t ci = 0; ci < ctx.chunk_count; ++ci) stats.triangles_drawn += ctx.chunks[ci].drawn;
  stats.triangles_drawn += ctx.sprites.triangles.size();
  stats.ms = ms_since(t0);
  return stats;
}

}  // namespace roomcast::render
