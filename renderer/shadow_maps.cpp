#include "renderer/shadow_maps.hpp"

// One file of about 650 lines on purpose: building the maps and classifying
// triangles against them share the grids' walks and the caster groups.

#include <algorithm>
#include <array>
#include <chrono>
#include <cmath>
#include <limits>
#include <mutex>
#include <thread>

#include <oneapi/tbb/parallel_for.h>
#include <glm/geometric.hpp>
#include <glm/mat4x4.hpp>

#include "renderer/transform.hpp"

namespace roomcast::render {
namespace {

using shadow_rules::bias_for;
using shadow_rules::normal_offset;
using shadow_rules::self_distance;
constexpr float infinity = std::numeric_limits<float>::infinity();

// A grid of depths and the rectangle of rows a task fills.
struct depth_grid {
  float* depth;
  int size;
  int row0, row1;                // [row0, row1)
  int col0 = 0, col1 = 1 << 30;  // [col0, col1)
  int row_base = 0;              // the row `depth` starts at (a band's first)
};

// Rasterizes one triangle into `g`, keeping the smaller depth per texel
// centre. x, y are in texels; `a` is the depth at each vertex, or with
// `reciprocal` its inverse (which is what is affine over a perspective
// face). Both windings count: every triangle casts from either side. Each
// row's span is solved from the edges, widened by a hundredth of a texel so
// that neighbours sharing an edge leave no gap for light to leak through.
void raster_min(const depth_grid& g, const float (&x)[3], const float (&y)[3], const float (&a)[3],
                bool reciprocal) {
  const float area = (x[1] - x[0]) * (y[2] - y[0]) - (y[1] - y[0]) * (x[2] - x[0]);
  if (!(std::abs(area) > 0.0f)) return;
  const float lo_x = std::min({x[0], x[1], x[2]}), hi_x = std::max({x[0], x[1], x[2]});
  const int iy0 = std::max(g.row0, int(std::ceil(std::min({y[0], y[1], y[2]}) - 0.5f)));
  const int iy1 = std::min(g.row1 - 1, int(std::floor(std::max({y[0], y[1], y[2]}) - 0.5f)));
  if (iy0 > iy1 || hi_x < 0.0f || lo_x > float(g.size)) return;
  const float inv_area = 1.0f / area;
  // Edge k is opposite vertex k: w_k = e_k(x, y), positive inside, summing to 1.
  float ex[3], ey[3], ec[3];
  for (int k = 0; k < 3; ++k) {
    const int i = (k + 1) % 3, j = (k + 2) % 3;
    ex[k] = (y[i] - y[j]) * inv_area;
    ey[k] = (x[j] - x[i]) * inv_area;
    ec[k] = (x[i] * y[j] - x[j] * y[i]) * inv_area;
  }
  const float ax = ex[0] * a[0] + ex[1] * a[1] + ex[2] * a[2];
  const float ay = ey[0] * a[0] + ey[1] * a[1] + ey[2] * a[2];
  const float ac = ec[0] * a[0] + ec[1] * a[1] + ec[2] * a[2];
  constexpr float widen = 0.01f;
  for (int iy = iy0; iy <= iy1; ++iy) {
    const float py = float(iy) + 0.5f;
    float left = lo_x - widen, right = hi_x + widen;
    for (int k = 0; k < 3; ++k) {
      const float c = ey[k] * py + ec[k];
      if (ex[k] > 0.0f)
        left = std::max(left, -c / ex[k] - widen);
      else if (ex[k] < 0.0f)
        right = std::min(right, -c / ex[k] + widen);
      else if (c < 0.0f)
        left = right + 1.0f;
    }
    const int ix0 = std::max(g.col0, int(std::ceil(left - 0.5f)));
    const int ix1 = std::min(std::min(g.size, g.col1) - 1, int(std::floor(right - 0.5f)));
    float* row = g.depth + std::size_t(iy - g.row_base) * std::size_t(g.size);
    const float row_a = ay * py + ac;
    for (int ix = ix0; ix <= ix1; ++ix) {
      const float v = ax * (float(ix) + 0.5f) + row_a;
      if (reciprocal && !(v > 0.0f)) continue;
      row[ix] = std::min(row[ix], reciprocal ? 1.0f / v : v);
    }
  }
}

// Every casting triangle of the scene in world space, three corners each,
// in groups of consecutive triangles of one model with their bounds, so that
// a cube face skips the groups outside it.
constexpr std::size_t triangles_per_group = 64;
struct caster_group {
  std::size_t first, end;  // into corners, three per triangle
  aabb bounds;
};
struct casters {
  std::vector<glm::vec3> corners;
  std::vector<caster_group> groups;
};

casters casting_triangles(const scene& s, bool parallel) {
  casters out;
  // Where each casting model's corners and groups go, so that models fill
  // their parts at once.
  struct part {
    const model_instance* model;
    std::size_t corners, groups;
  };
  std::vector<part> parts;
  std::size_t corners = 0, groups = 0;
  for (const model_instance& m : s.models) {
    if (!m.cast_shadows || !m.mesh) continue;
    parts.push_back({&m, corners, groups});
    corners += m.mesh->indices.size();
    groups += (m.mesh->indices.size() + 3 * triangles_per_group - 1) / (3 * triangles_per_group);
  }
  out.corners.resize(corners);
  out.groups.resize(groups);
  const auto fill = [&](std::size_t i) {
    const part& pt = parts[i];
    const mesh& m = *pt.model->mesh;
    const glm::mat4 to_world(model_matrix(*pt.model));
    std::vector<glm::vec3> world(m.positions.size());
    for (std::size_t v = 0; v < world.size(); ++v)
      world[v] = glm::vec3(to_world * glm::vec4(m.positions[v], 1.0f));
    for (std::size_t k = 0; k < m.indices.size(); ++k) {
      caster_group& g = out.groups[pt.groups + k / (3 * triangles_per_group)];
      if (k % (3 * triangles_per_group) == 0) g = {pt.corners + k, pt.corners + k, {}};
      const glm::vec3& p = world[m.indices[k]];
      out.corners[pt.corners + k] = p;
      g.end = pt.corners + k + 1;
      g.bounds.add(p);
    }
  };
  if (parallel)
    tbb::parallel_for(std::size_t(0), parts.size(), fill);
  else
    for (std::size_t i = 0; i < parts.size(); ++i) fill(i);
  return out;
}

// Whether box `b` lies wholly outside the frustum of a face (axis, sign) of
// a light at `light`: beyond one of its four side planes or behind its near plane.
bool outside_face(const aabb& b, const glm::vec3& light, int axis, float sign) {
  const int su = (axis + 1) % 3, sv = (axis + 2) % 3;
  unsigned all = 0x1f;
  for (int i = 0; i < 8; ++i) {
    const glm::vec3 c((i & 1) ? b.max.x : b.min.x, (i & 2) ? b.max.y : b.min.y, (i & 4) ? b.max.z : b.min.z);
    const glm::vec3 v = c - light;
    const float z = sign * v[axis];
    all &= unsigned(v[su] > z) | unsigned(v[su] < -z) << 1 | unsigned(v[sv] > z) << 2 |
           unsigned(v[sv] < -z) << 3 | unsigned(z < self_distance) << 4;
  }
  return all != 0;
}

// A cube face's frame: depth along axis `axis` (sign `sign`), s and t along
// the next two axes, divided by the depth.
struct face_frame {
  int axis;
  float sign;
};
face_frame frame_of(int face) {
  return {face / 2, (face & 1) ? -1.0f : 1.0f};
}

// A rectangle of texels [x0, x1) x [y0, y1) of one grid, to draw again.
struct texel_rect {
  int x0 = 0, y0 = 0, x1 = 0, y1 = 0;
  bool empty() const { return x0 >= x1 || y0 >= y1; }
  void add(const texel_rect& r) {
    if (r.empty()) return;
    if (empty()) {
      *this = r;
      return;
    }
    x0 = std::min(x0, r.x0);
    y0 = std::min(y0, r.y0);
    x1 = std::max(x1, r.x1);
    y1 = std::max(y1, r.y1);
  }
  bool meets(const texel_rect& r) const { return x0 < r.x1 && r.x0 < x1 && y0 < r.y1 && r.y0 < y1; }
};

// How far around a changed model's box its texels are drawn again: the
// rasterizer's widening and rounding.
constexpr int redraw_margin = 2;

// The texels of a grid of `size` within redraw_margin of [lo_x, hi_x] x [lo_y, hi_y].
texel_rect rect_around(float lo_x, float lo_y, float hi_x, float hi_y, int size) {
  const auto clamp = [&](float v) { return int(std::clamp(v, -1.0f, float(size) + 1.0f)); };
  return {std::max(0, clamp(std::floor(lo_x)) - redraw_margin),
          std::max(0, clamp(std::floor(lo_y)) - redraw_margin),
          std::min(size, clamp(std::ceil(hi_x)) + redraw_margin + 1),
          std::min(size, clamp(std::ceil(hi_y)) + redraw_margin + 1)};
}

// The texels of face `face` of a light at `light` (a grid of `size`) that the
// part of `box` in front of the light may cover.
texel_rect face_rect(const aabb& box, const glm::vec3& light, int face, int size) {
  const face_frame f = frame_of(face);
  if (box.empty() || outside_face(box, light, f.axis, f.sign)) return {};
  // Only the part in front of the light reaches the face.
  aabb b = box;
  if (f.sign > 0.0f)
    b.min[f.axis] = std::max(b.min[f.axis], light[f.axis] + self_distance);
  else
    b.max[f.axis] = std::min(b.max[f.axis], light[f.axis] - self_distance);
  if (!(b.min[f.axis] <= b.max[f.axis])) return {};
  const int su = (f.axis + 1) % 3, sv = (f.axis + 2) % 3;
  const float half = 0.5f * float(size);
  float lo_x = infinity, hi_x = -infinity, lo_y = infinity, hi_y = -infinity;
  for (int i = 0; i < 8; ++i) {
    const glm::vec3 c((i & 1) ? b.max.x : b.min.x, (i & 2) ? b.max.y : b.min.y, (i & 4) ? b.max.z : b.min.z);
    const glm::vec3 v = c - light;
    const float z = std::max(f.sign * v[f.axis], self_distance);
    const float x = (v[su] / z + 1.0f) * half, y = (v[sv] / z + 1.0f) * half;
    lo_x = std::min(lo_x, x);
    hi_x = std::max(hi_x, x);
    lo_y = std::min(lo_y, y);
    hi_y = std::max(hi_y, y);
  }
  return rect_around(lo_x, lo_y, hi_x, hi_y, size);
}

// The texels of the sun's map that box `b` may cover.
texel_rect sun_rect(const aabb& b, const shadow_maps::sun_map& m) {
  if (b.empty()) return {};
  float lo_x = infinity, hi_x = -infinity, lo_y = infinity, hi_y = -infinity;
  for (int i = 0; i < 8; ++i) {
    const glm::vec3 c((i & 1) ? b.max.x : b.min.x, (i & 2) ? b.max.y : b.min.y, (i & 4) ? b.max.z : b.min.z);
    const float x = (glm::dot(m.u_axis, c) - m.u0) / m.texel, y = (glm::dot(m.v_axis, c) - m.v0) / m.texel;
    lo_x = std::min(lo_x, x);
    hi_x = std::max(hi_x, x);
    lo_y = std::min(lo_y, y);
    hi_y = std::max(hi_y, y);
  }
  return rect_around(lo_x, lo_y, hi_x, hi_y, m.size);
}

// One casting triangle (corners t..t+2) on a face of a light's cube: clipped
// to the depth `self_distance` in front of the light, projected and rasterized.
void build_face_triangle(const std::vector<glm::vec3>& tris, std::size_t t, const glm::vec3& light,
                         face_frame f, const depth_grid& g) {
  const int su = (f.axis + 1) % 3, sv = (f.axis + 2) % 3;
  const float half = 0.5f * float(g.size);
  glm::vec3 in[3];
  unsigned outside = 0x3f;
  for (int k = 0; k < 3; ++k) {
    const glm::vec3 v = tris[t + std::size_t(k)] - light;
    in[k] = {v[su], v[sv], f.sign * v[f.axis]};
    const unsigned code = unsigned(in[k].x > in[k].z) | unsigned(in[k].x < -in[k].z) << 1 |
                          unsigned(in[k].y > in[k].z) << 2 | unsigned(in[k].y < -in[k].z) << 3 |
                          unsigned(in[k].z < self_distance) << 4;
    outside &= code;
  }
  if (outside) return;
  // Sutherland-Hodgman against z >= self_distance: at most four corners.
  glm::vec3 poly[4];
  int n = 0;
  for (int k = 0; k < 3; ++k) {
    const glm::vec3& p = in[k];
    const glm::vec3& q = in[(k + 1) % 3];
    const bool p_in = p.z >= self_distance, q_in = q.z >= self_distance;
    if (p_in) poly[n++] = p;
    if (p_in != q_in) poly[n++] = p + (q - p) * ((self_distance - p.z) / (q.z - p.z));
  }
  for (int k = 1; k + 1 < n; ++k) {
    const glm::vec3* c[3] = {&poly[0], &poly[k], &poly[k + 1]};
    float x[3], y[3], a[3];
    for (int j = 0; j < 3; ++j) {
      x[j] = (c[j]->x / c[j]->z + 1.0f) * half;
      y[j] = (c[j]->y / c[j]->z + 1.0f) * half;
      a[j] = 1.0f / c[j]->z;
    }
    raster_min(g, x, y, a, true);
  }
}

// One face of a light's cube: every casting group that reaches into it.
// Only the groups that reach rectangle `rect` of the face (the grid's rows
// and columns) are drawn.
void build_face(const casters& all, const glm::vec3& light, int face, const depth_grid& g,
                const texel_rect& rect) {
  const face_frame f = frame_of(face);
  const bool whole = rect.x0 == 0 && rect.y0 == 0 && rect.x1 == g.size && rect.y1 == g.size;
  for (const caster_group& group : all.groups) {
    if (outside_face(group.bounds, light, f.axis, f.sign)) continue;
    if (!whole && !face_rect(group.bounds, light, face, g.size).meets(rect)) continue;
    for (std::size_t t = group.first; t < group.end; t += 3) build_face_triangle(all.corners, t, light, f, g);
  }
}

// Rectangle `rect` of the sun's map (the grid's rows and columns): the groups that reach it.
void build_sun_rows(const casters& all, const shadow_maps::sun_map& m, depth_grid g, const texel_rect& rect) {
  const std::vector<glm::vec3>& tris = all.corners;
  for (const caster_group& group : all.groups) {
    if (!sun_rect(group.bounds, m).meets(rect)) continue;
    for (std::size_t t = group.first; t + 2 < group.end; t += 3) {
      float x[3], y[3], a[3];
      for (int k = 0; k < 3; ++k) {
        const glm::vec3& p = tris[t + std::size_t(k)];
        x[k] = (glm::dot(m.u_axis, p) - m.u0) / m.texel;
        y[k] = (glm::dot(m.v_axis, p) - m.v0) / m.texel;
        a[k] = glm::dot(m.travel, p) - m.d0;
      }
      raster_min(g, x, y, a, false);
    }
  }
}

// The sun's frame and the map's extent: the casting geometry's bounds across
// the sun's direction, one texel of margin.
shadow_maps::sun_map sun_frame(const std::vector<glm::vec3>& tris, const glm::vec3& direction, int size) {
  shadow_maps::sun_map m;
  m.present = true;
  m.travel = glm::normalize(direction);
  const glm::vec3 helper = std::abs(m.travel.y) < 0.9f ? glm::vec3(0, 1, 0) : glm::vec3(1, 0, 0);
  m.u_axis = glm::normalize(glm::cross(helper, m.travel));
  m.v_axis = glm::cross(m.travel, m.u_axis);
  float u_lo = infinity, u_hi = -infinity, v_lo = infinity, v_hi = -infinity, d_lo = infinity;
  for (const glm::vec3& p : tris) {
    d_lo = std::min(d_lo, glm::dot(m.travel, p));
    const float u = glm::dot(m.u_axis, p), v = glm::dot(m.v_axis, p);
    u_lo = std::min(u_lo, u);
    u_hi = std::max(u_hi, u);
    v_lo = std::min(v_lo, v);
    v_hi = std::max(v_hi, v);
  }
  m.size = size;
  if (tris.empty()) return m;
  m.texel = std::max({u_hi - u_lo, v_hi - v_lo, 1e-3f}) / float(size - 2);
  m.u0 = u_lo - m.texel;
  m.v0 = v_lo - m.texel;
  m.d0 = d_lo - 1.0f;
  return m;
}

using coverage = shadow_maps::coverage;

// Texels a triangle's classification may visit; beyond that (a wall seen
// from close by) it is left to its pixels.
constexpr float max_classified_texels = float(1 << 20);
// How far around a triangle's texels its pixels may look (the normal offset
// of a lookup, and rounding), in texels.
constexpr float classify_margin = 1.0f;
// The area (m^2) below which a triangle is left to its pixels.
constexpr float min_classified_area = 0.0025f;
// Triangles per classification task.
constexpr std::size_t triangles_per_task = 1024;

// The texel rectangle [x0, x1] x [y0, y1] around points x, y (in texels) in a
// grid of `size`; false when it is too large to visit.
struct texel_box {
  int x0, y0, x1, y1;
};
bool box_around(const float* x, const float* y, int n, int size, texel_box& b) {
  float lo_x = infinity, hi_x = -infinity, lo_y = infinity, hi_y = -infinity;
  for (int k = 0; k < n; ++k) {
    lo_x = std::min(lo_x, x[k] - classify_margin);
    hi_x = std::max(hi_x, x[k] + classify_margin);
    lo_y = std::min(lo_y, y[k] - classify_margin);
    hi_y = std::max(hi_y, y[k] + classify_margin);
  }
  if (!((hi_x - lo_x) * (hi_y - lo_y) <= max_classified_texels)) return false;
  b = {std::max(0, int(std::floor(lo_x))), std::max(0, int(std::floor(lo_y))),
       std::min(size - 1, int(std::floor(hi_x))), std::min(size - 1, int(std::floor(hi_y)))};
  return true;
}

coverage verdict(bool any_lit, bool any_shadowed) {
  if (any_lit && !any_shadowed) return coverage::lit;
  if (any_shadowed && !any_lit) return coverage::shadowed;
  return coverage::mixed;
}

// A depth grid with the smallest and largest depth of each block x block
// square of texels, so that classification settles a whole square at once.
constexpr int block = 8;
struct grid_view {
  const shadow_maps::face_grid* const* bands;  // of band_rows rows each
  int band_rows;
  int size;
  float depth(int x, int y) const {
    return bands[y / band_rows]->depth[std::size_t(y % band_rows) * std::size_t(size) + std::size_t(x)];
  }
  float lo(int bx, int by) const {
    const int rows = band_rows / block;
    return bands[by / rows]->block_min[std::size_t(by % rows) * std::size_t(size / block) + std::size_t(bx)];
  }
  float hi(int bx, int by) const {
    const int rows = band_rows / block;
    return bands[by / rows]->block_max[std::size_t(by % rows) * std::size_t(size / block) + std::size_t(bx)];
  }
};

// The texels whose centres lie within `classify_margin` of a convex polygon
// (x, y in texels): only they are compared, so that a neighbour standing
// higher than a triangle does not count against it.
struct texel_region {
  int n = 0;
  float ex[8], ey[8], ec[8];  // per edge, the distance of (x, y) inside it: ex x + ey y + ec

  texel_region(const float* x, const float* y, int count) {
    float area = 0.0f;
    for (int k = 0; k < count; ++k) area += x[k] * y[(k + 1) % count] - x[(k + 1) % count] * y[k];
    const float sign = area >= 0.0f ? 1.0f : -1.0f;
    for (int k = 0; k < count; ++k) {
      const int j = (k + 1) % count;
      const float dx = x[j] - x[k], dy = y[j] - y[k];
      const float len = std::sqrt(dx * dx + dy * dy);
      if (!(len > 1e-6f)) continue;
      ex[n] = -sign * dy / len;
      ey[n] = sign * dx / len;
      ec[n] = -(ex[n] * x[k] + ey[n] * y[k]);
      ++n;
    }
  }
  bool holds(float x, float y) const {
    for (int k = 0; k < n; ++k)
      if (ex[k] * x + ey[k] * y + ec[k] < -classify_margin) return false;
    return true;
  }
  // Whether no point of the rectangle [x0, x1] x [y0, y1] is within the margin.
  bool misses(float x0, float y0, float x1, float y1) const {
    for (int k = 0; k < n; ++k) {
      const float best = ec[k] + std::max(ex[k] * x0, ex[k] * x1) + std::max(ey[k] * y0, ey[k] * y1);
      if (best < -classify_margin) return true;
    }
    return false;
  }
};

// Compares a triangle's plane, whose depth at texel (x, y) is plane(x, y)
// (negative: the plane does not reach it), with the grid over the texels of
// `region` in box `b`: lit where the stored depth is no nearer than the
// plane's less `slack`. A square of texels whose range settles it is not
// visited texel by texel; the plane's depth over a rectangle lies between
// its values at the corners.
template <class Plane>
coverage walk(const grid_view& g, const texel_box& b, const texel_region& region, float slack, Plane plane) {
  bool any_lit = false, any_shadowed = false;
  for (int by = b.y0 / block; by <= b.y1 / block; ++by)
    for (int bx = b.x0 / block; bx <= b.x1 / block; ++bx) {
      const int x0 = std::max(b.x0, bx * block), x1 = std::min(b.x1, bx * block + block - 1);
      const int y0 = std::max(b.y0, by * block), y1 = std::min(b.y1, by * block + block - 1);
      if (region.misses(float(x0) + 0.5f, float(y0) + 0.5f, float(x1) + 0.5f, float(y1) + 0.5f)) continue;
      const float corner[4] = {plane(x0, y0), plane(x1, y0), plane(x0, y1), plane(x1, y1)};
      const float lo = std::min({corner[0], corner[1], corner[2], corner[3]});
      const float hi = std::max({corner[0], corner[1], corner[2], corner[3]});
      if (!(lo > 0.0f)) return coverage::mixed;
      if (g.lo(bx, by) >= hi - slack) {
        any_lit = true;
      } else if (g.hi(bx, by) < lo - slack) {
        any_shadowed = true;
      } else {
        for (int y = y0; y <= y1; ++y)
          for (int x = x0; x <= x1; ++x) {
            if (!region.holds(float(x) + 0.5f, float(y) + 0.5f)) continue;
            if (g.depth(x, y) >= plane(x, y) - slack)
              any_lit = true;
            else
              any_shadowed = true;
          }
      }
      if (any_lit && any_shadowed) return coverage::mixed;
    }
  return verdict(any_lit, any_shadowed);
}

// A triangle (world corners p, unit normal n) against one light's cube:
// against each face it reaches, the part of it within the face's frustum
// (widened by the margin, so that lookups near the face's edge are covered),
// its plane compared with the stored depth at every texel of that part's
// box, with the slack of a lookup at its farthest corner. A triangle that
// comes within a few centimetres of the light is left to its pixels.
coverage classify_cube(const shadow_maps::cube& c, const glm::vec3 (&p)[3], const glm::vec3& n) {
  if (!(std::abs(glm::dot(n, c.position - p[0])) > 4.0f * self_distance)) return coverage::mixed;
  const float half = 0.5f * float(c.size);
  const float widen = 1.0f + classify_margin / half;
  const glm::vec3 centre = (p[0] + p[1] + p[2]) / 3.0f - c.position;
  const float cos_theta = std::abs(glm::dot(n, centre)) / std::max(glm::length(centre), 1e-6f);
  bool any_lit = false, any_shadowed = false;
  for (int face = 0; face < 6; ++face) {
    const face_frame fr = frame_of(face);
    const int su = (fr.axis + 1) % 3, sv = (fr.axis + 2) % 3;
    glm::vec3 local[3];
    for (int k = 0; k < 3; ++k) {
      const glm::vec3 v = p[k] - c.position;
      local[k] = {v[su], v[sv], fr.sign * v[fr.axis]};
    }
    // Sutherland-Hodgman against the five planes of the widened frustum,
    // each as a signed distance that is positive inside.
    glm::vec3 poly[8], next[8];
    int count = 3;
    std::copy(std::begin(local), std::end(local), poly);
    const auto inside = [&](const glm::vec3& q, int plane) {
      switch (plane) {
        case 0:
          return q.z - 2.0f * self_distance;
        case 1:
          return widen * q.z - q.x;
        case 2:
          return widen * q.z + q.x;
        case 3:
          return widen * q.z - q.y;
        default:
          return widen * q.z + q.y;
      }
    };
    for (int plane = 0; plane < 5 && count > 0; ++plane) {
      int out = 0;
      for (int k = 0; k < count; ++k) {
        const glm::vec3& a = poly[k];
        const glm::vec3& b = poly[(k + 1) % count];
        const float da = inside(a, plane), db = inside(b, plane);
        if (da >= 0.0f && out < 8) next[out++] = a;
        if ((da >= 0.0f) != (db >= 0.0f) && out < 8) next[out++] = a + (b - a) * (da / (da - db));
      }
      count = out;
      std::copy(next, next + out, poly);
    }
    if (count < 3) continue;
    float x[8], y[8], z_min = infinity, r_max = 0.0f;
    for (int k = 0; k < count; ++k) {
      x[k] = (poly[k].x / poly[k].z + 1.0f) * half;
      y[k] = (poly[k].y / poly[k].z + 1.0f) * half;
      z_min = std::min(z_min, poly[k].z);
      r_max = std::max(r_max, glm::length(poly[k]));
    }
    texel_box b;
    if (!box_around(x, y, count, c.size, b)) return coverage::mixed;
    // On the plane, 1/z is affine in (s, t): (nf . (s, t, 1)) / (nf . corner).
    const glm::vec3 nf = glm::cross(local[1] - local[0], local[2] - local[0]);
    const float c0 = glm::dot(nf, local[0]);
    if (!(std::abs(c0) > 1e-12f)) return coverage::mixed;
    const float texel_world = 2.0f * r_max * r_max / (z_min * float(c.size));
    const float slack = bias_for(texel_world, cos_theta) + normal_offset * texel_world;
    const shadow_maps::face_grid* fg = c.faces[std::size_t(face)].get();
    const grid_view g{&fg, c.size, c.size};
    const coverage here = walk(g, b, texel_region(x, y, count), slack, [&](int ix, int iy) {
      const float s = (float(ix) + 0.5f) / half - 1.0f, t = (float(iy) + 0.5f) / half - 1.0f;
      const float inv_z = (nf.x * s + nf.y * t + nf.z) / c0;
      return inv_z > 0.0f ? 1.0f / inv_z : -1.0f;
    });
    if (here == coverage::mixed) return coverage::mixed;
    (here == coverage::lit ? any_lit : any_shadowed) = true;
    if (any_lit && any_shadowed) return coverage::mixed;
  }
  return verdict(any_lit, any_shadowed);
}

// The same against the sun's map, where depth is affine in the map's texels.
coverage classify_sun(const shadow_maps::sun_map& m, const glm::vec3 (&p)[3], const glm::vec3& n) {
  float x[3], y[3], d[3];
  for (int k = 0; k < 3; ++k) {
    x[k] = (glm::dot(m.u_axis, p[k]) - m.u0) / m.texel;
    y[k] = (glm::dot(m.v_axis, p[k]) - m.v0) / m.texel;
    d[k] = glm::dot(m.travel, p[k]) - m.d0;
  }
  const float area = (x[1] - x[0]) * (y[2] - y[0]) - (y[1] - y[0]) * (x[2] - x[0]);
  if (!(std::abs(area) > 1e-3f)) return coverage::mixed;
  texel_box b;
  if (!box_around(x, y, 3, m.size, b)) return coverage::mixed;
  // d = d0 + gx (x - x0) + gy (y - y0) over the plane.
  const float gx = ((d[1] - d[0]) * (y[2] - y[0]) - (d[2] - d[0]) * (y[1] - y[0])) / area;
  const float gy = ((d[2] - d[0]) * (x[1] - x[0]) - (d[1] - d[0]) * (x[2] - x[0])) / area;
  const float slack = bias_for(m.texel, std::abs(glm::dot(n, m.travel))) + normal_offset * m.texel;
  // A box that lies off the map is lit: nothing casts there.
  if (b.x0 > b.x1 || b.y0 > b.y1) return coverage::lit;
  const grid_view g{m.band_view.data(), shadow_maps::sun_map::band_rows, m.size};
  return walk(g, b, texel_region(x, y, 3), slack, [&](int ix, int iy) {
    return d[0] + gx * (float(ix) + 0.5f - x[0]) + gy * (float(iy) + 0.5f - y[0]);
  });
}

// The models whose placement the maps depend on, and what of them.
bool keyed(const model_instance& m) {
  return m.mesh && (m.cast_shadows || m.receive_shadows);
}
shadow_maps::model_key key_of(const model_instance& m) {
  shadow_maps::model_key k{m.mesh, m.position, m.rotation, m.scale, m.pivot, m.cast_shadows, {}};
  const glm::mat4 to_world(model_matrix(m));
  const aabb& b = m.mesh->bounds;
  if (!b.empty())
    for (int i = 0; i < 8; ++i)
      k.bounds.add(glm::vec3(to_world * glm::vec4((i & 1) ? b.max.x : b.min.x, (i & 2) ? b.max.y : b.min.y,
                                                  (i & 4) ? b.max.z : b.min.z, 1.0f)));
  return k;
}

template <class F>
void run(std::size_t count, bool parallel, F&& f) {
  if (parallel)
    tbb::parallel_for(std::size_t(0), count, f);
  else
    for (std::size_t i = 0; i < count; ++i) f(i);
}

}  // namespace

namespace {

// The world boxes of the casting models in one list of keys and not in the
// other (moved, added, removed, or no longer casting): what an edit changed.
std::vector<aabb> changed_casters(const std::vector<shadow_maps::model_key>& before,
                                  const std::vector<shadow_maps::model_key>& now) {
  std::vector<aabb> out;
  std::vector<bool> matched(before.size(), false);
  for (std::size_t i = 0; i < now.size(); ++i) {
    if (!now[i].casts) continue;
    // Most keys stay where they were: look there first.
    std::size_t j = i < before.size() && !matched[i] && before[i] == now[i] ? i : before.size();
    for (std::size_t k = 0; j == before.size() && k < before.size(); ++k)
      if (!matched[k] && before[k] == now[i]) j = k;
    if (j < before.size())
      matched[j] = true;
    else
      out.push_back(now[i].bounds);
  }
  for (std::size_t k = 0; k < before.size(); ++k)
    if (before[k].casts && !matched[k]) out.push_back(before[k].bounds);
  return out;
}

void fill_rect(float* depth, int size, const texel_rect& r) {
  for (int y = r.y0; y < r.y1; ++y)
    std::fill(depth + std::size_t(y) * std::size_t(size) + std::size_t(r.x0),
              depth + std::size_t(y) * std::size_t(size) + std::size_t(r.x1), infinity);
}

// The block ranges of the blocks of rectangle `r`.
void block_ranges_of(const float* depth, int size, const texel_rect& r, float* lo, float* hi) {
  const int blocks = size / block;
  for (int by = r.y0 / block; by < (r.y1 + block - 1) / block; ++by)
    for (int bx = r.x0 / block; bx < (r.x1 + block - 1) / block; ++bx) {
      float mn = infinity, mx = -infinity;
      for (int y = by * block; y < (by + 1) * block; ++y)
        for (int x = bx * block; x < (bx + 1) * block; ++x) {
          mn = std::min(mn, depth[std::size_t(y) * std::size_t(size) + std::size_t(x)]);
          mx = std::max(mx, depth[std::size_t(y) * std::size_t(size) + std::size_t(x)]);
        }
      lo[by * blocks + bx] = mn;
      hi[by * blocks + bx] = mx;
    }
}

}  // namespace

const shadow_maps::sun_map shadow_maps::no_sun_{};

std::shared_ptr<const shadow_maps> shadow_maps::build(const scene& s, bool parallel,
                                                      const shadow_map_settings& settings,
                                                      const shadow_maps* before) {
  auto out = std::make_shared<shadow_maps>();
  out->source_made_ = s.shadow_data ? s.shadow_data->made : std::chrono::steady_clock::now();
  for (const model_instance& m : s.models)
    if (keyed(m)) out->models_.push_back(key_of(m));
  for (const point_light& l : s.lights) out->light_positions_.push_back(l.position);
  out->has_sun_ = s.sun.has_value();
  if (s.sun) out->sun_direction_ = s.sun->direction;
  const casters tris = casting_triangles(s, parallel);
  const std::vector<aabb> changed =
      before ? changed_casters(before->models_, out->models_) : std::vector<aabb>{};

  // Cube faces shrink (by halves) until every light's cube fits the budget beside the sun's map.
  const bool sun = s.sun && s.sun->power > 0.0f && glm::length(s.sun->direction) > 0.0f;
  const std::size_t sun_bytes = sun ? std::size_t(settings.sun_size) * settings.sun_size * sizeof(float) : 0;
  int cube_size = settings.cube_size;
  while (cube_size > 16 &&
         s.lights.size() * 6 * std::size_t(cube_size) * cube_size * sizeof(float) + sun_bytes >
             settings.budget_bytes)
    cube_size /= 2;

  // What is drawn again: per light, per face, a rectangle; then the sun's.
  // A cube or sun map nothing changed for is shared with `before`; one a
  // change reaches is copied and drawn again where the change was.
  std::vector<std::array<texel_rect, 6>> redraw(s.lights.size());
  std::vector<std::shared_ptr<cube>> fresh(s.lights.size());
  out->cubes_.resize(s.lights.size());
  out->reused_light_.assign(s.lights.size(), no_light);
  out->from_light_.assign(s.lights.size(), no_light);
  for (std::size_t i = 0; i < s.lights.size(); ++i) {
    const glm::vec3 position = s.lights[i].position;
    std::size_t old = no_light;
    if (before)
      for (std::size_t k = 0; k < before->cubes_.size() && old == no_light; ++k)
        if (before->cubes_[k]->position == position && before->cubes_[k]->size == cube_size) old = k;
    out->from_light_[i] = old;
    if (old != no_light) {
      bool any = false;
      for (int face = 0; face < 6; ++face) {
        for (const aabb& b : changed)
          redraw[i][std::size_t(face)].add(face_rect(b, position, face, cube_size));
        any = any || !redraw[i][std::size_t(face)].empty();
      }
      if (!any) {
        out->cubes_[i] = before->cubes_[old];
        out->reused_light_[i] = old;
        continue;
      }
      fresh[i] = std::make_shared<cube>(*before->cubes_[old]);
    } else {
      fresh[i] = std::make_shared<cube>();
      fresh[i]->position = position;
      fresh[i]->size = cube_size;
      redraw[i].fill({0, 0, cube_size, cube_size});
    }
    out->cubes_[i] = fresh[i];
  }
  std::shared_ptr<sun_map> fresh_sun;
  texel_rect sun_redraw;
  out->reused_sun_ = false;
  if (sun) {
    sun_map frame = sun_frame(tris.corners, s.sun->direction, settings.sun_size);
    const sun_map* old = before && before->sun_ ? before->sun_.get() : nullptr;
    if (old && old->size == frame.size && old->travel == frame.travel && old->u0 == frame.u0 &&
        old->v0 == frame.v0 && old->texel == frame.texel && old->d0 == frame.d0) {
      for (const aabb& b : changed) sun_redraw.add(sun_rect(b, *old));
      if (sun_redraw.empty()) {
        out->sun_ = before->sun_;
        out->reused_sun_ = true;
      } else {
        fresh_sun = std::make_shared<sun_map>(*old);
      }
      out->sun_from_before_ = true;
    } else {
      fresh_sun = std::make_shared<sun_map>(std::move(frame));
      fresh_sun->bands.resize(std::size_t((fresh_sun->size + sun_map::band_rows - 1) / sun_map::band_rows));
      sun_redraw = {0, 0, fresh_sun->size, fresh_sun->size};
    }
    if (fresh_sun) out->sun_ = fresh_sun;
  }

  // The drawing, a task per face that has anything to draw and per band of the sun's rows.
  struct task {
    std::size_t light;  // no_light: the sun
    int face;
    texel_rect rect;
  };
  std::vector<task> tasks;
  for (std::size_t i = 0; i < s.lights.size(); ++i)
    if (fresh[i])
      for (int face = 0; face < 6; ++face)
        if (!redraw[i][std::size_t(face)].empty()) tasks.push_back({i, face, redraw[i][std::size_t(face)]});
  if (fresh_sun)
    for (int band = sun_redraw.y0 / sun_map::band_rows; band * sun_map::band_rows < sun_redraw.y1; ++band)
      tasks.push_back({no_light,
                       band,
                       {sun_redraw.x0, std::max(sun_redraw.y0, band * sun_map::band_rows), sun_redraw.x1,
                        std::min(sun_redraw.y1, (band + 1) * sun_map::band_rows)}});
  run(tasks.size(), parallel, [&](std::size_t k) {
    const task& t = tasks[k];
    // The face or band before, copied, or a new one.
    const auto fresh_grid = [](const std::shared_ptr<const face_grid>& was, int rows, int size) {
      auto grid = was ? std::make_shared<face_grid>(*was) : std::make_shared<face_grid>();
      if (!was) {
        grid->depth.assign(std::size_t(rows) * std::size_t(size), infinity);
        grid->block_min.resize(grid->depth.size() / (block * block));
        grid->block_max.resize(grid->block_min.size());
      }
      return grid;
    };
    if (t.light == no_light) {
      sun_map& m = *fresh_sun;
      const int row_base = t.face * sun_map::band_rows;
      auto grid =
          fresh_grid(m.bands[std::size_t(t.face)], std::min(sun_map::band_rows, m.size - row_base), m.size);
      const texel_rect local{t.rect.x0, t.rect.y0 - row_base, t.rect.x1, t.rect.y1 - row_base};
      fill_rect(grid->depth.data(), m.size, local);
      build_sun_rows(tris, m,
                     {grid->depth.data(), m.size, t.rect.y0, t.rect.y1, t.rect.x0, t.rect.x1, row_base},
                     t.rect);
      block_ranges_of(grid->depth.data(), m.size, local, grid->block_min.data(), grid->block_max.data());
      m.bands[std::size_t(t.face)] = std::move(grid);
      return;
    }
    cube& c = *fresh[t.light];
    auto grid = fresh_grid(c.faces[std::size_t(t.face)], c.size, c.size);
    float* depth = grid->depth.data();
    fill_rect(depth, c.size, t.rect);
    build_face(tris, c.position, t.face, {depth, c.size, t.rect.y0, t.rect.y1, t.rect.x0, t.rect.x1}, t.rect);
    block_ranges_of(depth, c.size, t.rect, grid->block_min.data(), grid->block_max.data());
    c.faces[std::size_t(t.face)] = std::move(grid);
  });
  if (fresh_sun) {
    fresh_sun->band_view.clear();
    for (const auto& band : fresh_sun->bands) fresh_sun->band_view.push_back(band.get());
  }
  out->classify(s, parallel, before, changed);
  return out;
}

void shadow_maps::classify(const scene& s, bool parallel, const shadow_maps* before,
                           const std::vector<aabb>& changed) {
  // Whether a change may reach the texels between a triangle and a light:
  // a changed caster's box meets the box of the triangle and the light (or,
  // for the sun, the triangle and where its light comes from), widened by
  // what a lookup's texel and offset may add.
  constexpr float reach = 0.05f;
  const auto meets_change = [&](const aabb& hull) {
    for (const aabb& b : changed)
      if (b.min.x <= hull.max.x + reach && hull.min.x <= b.max.x + reach && b.min.y <= hull.max.y + reach &&
          hull.min.y <= b.max.y + reach && b.min.z <= hull.max.z + reach && hull.min.z <= b.max.z + reach)
        return true;
    return false;
  };
  struct job {
    std::size_t model;
    std::uint32_t first, end;
    std::size_t old_start;  // the same model's classification in `before`, or no_coverage
  };
  std::vector<job> jobs;
  const std::size_t per_triangle = cubes_.size() + 1;
  const std::size_t old_per_triangle = before ? before->cubes_.size() + 1 : 0;
  coverage_start_.assign(s.models.size(), no_coverage);
  coverage_mesh_.assign(s.models.size(), nullptr);
  key_coverage_.assign(models_.size(), no_coverage);
  std::vector<bool> taken(before ? before->models_.size() : 0, false);
  std::size_t total = 0, key = 0;
  for (std::size_t i = 0; i < s.models.size(); ++i) {
    const model_instance& m = s.models[i];
    if (!keyed(m)) continue;
    const std::size_t this_key = key++;
    if (!m.receive_shadows) continue;
    coverage_start_[i] = total;
    key_coverage_[this_key] = total;
    coverage_mesh_[i] = m.mesh.get();
    // The same model, placed the same, in `before`: its classification holds
    // for every light whose map was not drawn again.
    std::size_t old_start = no_coverage;
    if (before) {
      const std::vector<model_key>& old = before->models_;
      std::size_t j = this_key < old.size() && !taken[this_key] && old[this_key] == models_[this_key]
                          ? this_key
                          : old.size();
      for (std::size_t k = 0; j == old.size() && k < old.size(); ++k)
        if (!taken[k] && old[k] == models_[this_key]) j = k;
      if (j < old.size() && before->key_coverage_[j] != no_coverage) {
        taken[j] = true;
        old_start = before->key_coverage_[j];
      }
    }
    const std::size_t tris = m.mesh->triangle_count();
    total += tris * per_triangle;
    for (std::size_t t = 0; t < tris; t += triangles_per_task)
      jobs.push_back({i, std::uint32_t(t), std::uint32_t(std::min(tris, t + triangles_per_task)), old_start});
  }
  coverage_.assign(total, coverage::mixed);
  run(jobs.size(), parallel, [&](std::size_t j) {
    const model_instance& m = s.models[jobs[j].model];
    const glm::mat4 to_world(model_matrix(m));
    const coverage* old =
        jobs[j].old_start == no_coverage ? nullptr : before->coverage_.data() + jobs[j].old_start;
    for (std::uint32_t t = jobs[j].first; t < jobs[j].end; ++t) {
      coverage* out = coverage_.data() + coverage_start_[jobs[j].model] + std::size_t(t) * per_triangle;
      const coverage* was = old ? old + std::size_t(t) * old_per_triangle : nullptr;
      bool all_kept = was != nullptr;
      if (was) {
        for (std::size_t l = 0; l < cubes_.size(); ++l) {
          if (reused_light_[l] != no_light)
            out[l] = was[reused_light_[l]];
          else
            all_kept = false;
        }
        if (reused_sun_)
          out[cubes_.size()] = was[old_per_triangle - 1];
        else
          all_kept = false;
      }
      if (all_kept) continue;
      glm::vec3 p[3];
      for (int k = 0; k < 3; ++k)
        p[k] = glm::vec3(
            to_world *
            glm::vec4(m.mesh->positions[m.mesh->indices[std::size_t(t) * 3 + std::size_t(k)]], 1.0f));
      const glm::vec3 g = glm::cross(p[1] - p[0], p[2] - p[0]);
      const float len = glm::length(g);
      // A small triangle covers few pixels, which may as well look up the
      // maps themselves: classifying the many of a dense mesh costs more.
      if (!(len > 2.0f * min_classified_area)) continue;
      const glm::vec3 n = g / len;
      aabb own;
      for (const glm::vec3& q : p) own.add(q);
      for (std::size_t l = 0; l < cubes_.size(); ++l) {
        if (was && reused_light_[l] != no_light) continue;
        if (was && from_light_[l] != no_light) {
          aabb hull = own;
          hull.add(cubes_[l]->position);
          if (!meets_change(hull)) {
            out[l] = was[from_light_[l]];
            continue;
          }
        }
        out[l] = classify_cube(*cubes_[l], p, n);
      }
      if (was && reused_sun_) continue;
      if (was && sun_from_before_ && sun_) {
        aabb hull = own;
        for (const glm::vec3& q : p) hull.add(q - sun_->travel * (glm::dot(sun_->travel, q) - sun_->d0));
        if (!meets_change(hull)) {
          out[cubes_.size()] = was[old_per_triangle - 1];
          continue;
        }
      }
      out[cubes_.size()] = sun_ ? classify_sun(*sun_, p, n) : coverage::lit;
    }
  });
}

bool shadow_maps::matches(const scene& s) const {
  if (s.lights.size() != light_positions_.size() || s.sun.has_value() != has_sun_) return false;
  if (s.sun && s.sun->direction != sun_direction_) return false;
  // A sun map exists only for a sun that lights anything.
  if (s.sun && (s.sun->power > 0.0f) != (sun_ != nullptr) && glm::length(s.sun->direction) > 0.0f)
    return false;
  for (std::size_t i = 0; i < s.lights.size(); ++i)
    if (s.lights[i].position != light_positions_[i]) return false;
  std::size_t k = 0;
  for (const model_instance& m : s.models) {
    if (!keyed(m)) continue;
    if (k == models_.size()) return false;
    const model_key& key = models_[k];
    if (key.geometry != m.mesh || key.position != m.position || key.rotation != m.rotation ||
        key.scale != m.scale || key.pivot != m.pivot || key.casts != m.cast_shadows)
      return false;
    ++k;
  }
  return k == models_.size();
}

bool shadow_maps::sees_light(std::size_t light, const glm::vec3& point, const glm::vec3& normal) const {
  // Another scene's maps (see maps_for_frame) may have fewer lights.
  if (light >= cubes_.size()) return true;
  const cube& c = *cubes_[light];
  const glm::vec3 to_light = c.position - point;
  const float dist = glm::length(to_light);
  if (!(dist > self_distance)) return true;
  const float cos_theta = glm::dot(normal, to_light) / dist;
  // The point moves off its surface, toward the light's side, by about a
  // texel, so that a surface the light grazes does not shadow itself.
  const glm::vec3 p = point + normal * (normal_offset * 2.0f * dist / float(c.size));
  const glm::vec3 v = p - c.position;
  const glm::vec3 a = glm::abs(v);
  const int axis = a.x >= a.y && a.x >= a.z ? 0 : (a.y >= a.z ? 1 : 2);
  const float z = a[axis];
  if (!(z > self_distance)) return true;
  const int face = 2 * axis + (v[axis] < 0.0f ? 1 : 0);
  const float half = 0.5f * float(c.size);
  const int ix = std::clamp(int((v[(axis + 1) % 3] / z + 1.0f) * half), 0, c.size - 1);
  const int iy = std::clamp(int((v[(axis + 2) % 3] / z + 1.0f) * half), 0, c.size - 1);
  const float stored = c.faces[std::size_t(face)]->depth[std::size_t(iy) * c.size + std::size_t(ix)];
  const float r = glm::length(v);
  // A texel spans 2/size in s and t, which at the point is r/z times that across the ray.
  const float texel_world = 2.0f * r * r / (z * float(c.size));
  return stored >= z - bias_for(texel_world, cos_theta) * (z / r);
}

bool shadow_maps::sees_sun(const glm::vec3& point, const glm::vec3& normal) const {
  if (!sun_) return true;
  const sun_map& m = *sun_;
  const float cos_theta = -glm::dot(normal, m.travel);
  const glm::vec3 p = point + normal * (normal_offset * m.texel);
  const int ix = int(std::floor((glm::dot(m.u_axis, p) - m.u0) / m.texel));
  const int iy = int(std::floor((glm::dot(m.v_axis, p) - m.v0) / m.texel));
  if (ix < 0 || iy < 0 || ix >= m.size || iy >= m.size) return true;
  const float stored = m.at(ix, iy);
  return stored >= glm::dot(m.travel, p) - m.d0 - bias_for(m.texel, cos_theta);
}

std::size_t shadow_maps::bytes() const {
  std::size_t n = 0;
  if (sun_)
    for (const auto& band : sun_->bands) n += band->depth.size() * sizeof(float);
  for (const auto& c : cubes_)
    for (const auto& f : c->faces) n += f->depth.size() * sizeof(float);
  return n + coverage_.size() * sizeof(coverage) + coverage_start_.size() * sizeof(std::size_t);
}

namespace {

// Builds the maps of a copy of a scene on a thread of its own and makes them
// the lineage's latest. The copy shares the scene's meshes; the thread holds
// the lineage, so it may outlive the snapshot.
// `before`: the lineage's latest, from which what an edit did not reach is kept.
void build_in_background(const scene& s, std::shared_ptr<shadow_lineage> lineage,
                         std::shared_ptr<const shadow_maps> before) {
  scene copy = s;
  lineage->building = true;
  lineage->building_made = s.shadow_data->made;
  std::thread([copy = std::move(copy), lineage = std::move(lineage), before = std::move(before)]() mutable {
    for (;;) {
      auto maps = shadow_maps::build(copy, true, {}, before.get());
      std::lock_guard lock(lineage->mutex);
      lineage->latest = maps;
      if (!lineage->wanted) {
        lineage->building = false;
        return;
      }
      copy = *lineage->wanted;
      lineage->wanted.reset();
      lineage->building_made = copy.shadow_data->made;
      before = std::move(maps);
    }
  }).detach();
}

// Has `s`'s maps built in the background from its lineage's latest: now if
// no build runs, else as soon as the running one is done (unless that one is
// for `s` or a newer snapshot). Called with the lineage's mutex held.
void want_maps(const scene& s, shadow_lineage& lineage) {
  if (!lineage.latest) return;
  const auto made = s.shadow_data->made;
  if (!lineage.building) {
    build_in_background(s, s.shadow_data->lineage, lineage.latest);
    return;
  }
  if (lineage.building_made >= made) return;
  if (!lineage.wanted || lineage.wanted->shadow_data->made < made)
    lineage.wanted = std::make_shared<const scene>(s);
}

// The maps a frame of `slot`'s scene is drawn with: the snapshots of its
// lineage made up to the one they were built from are shown now. Called
// with the lineage's mutex held when `locked`.
maps_for_frame shown(shadow_slot& slot, std::shared_ptr<const shadow_maps> maps, bool exact,
                     bool locked = false) {
  maps_for_frame out{std::move(maps), exact};
  if (!slot.lineage) return out;
  const auto now = std::chrono::steady_clock::now();
  std::unique_lock line(slot.lineage->mutex, std::defer_lock);
  if (!locked) line.lock();
  auto& unshown = slot.lineage->unshown;
  while (!unshown.empty() && unshown.front() <= out.maps->source_made()) {
    if (out.shown < maps_for_frame::shown_kept)
      out.shown_ms[out.shown] = std::chrono::duration<double, std::milli>(now - unshown.front()).count();
    ++out.shown;
    unshown.pop_front();
  }
  return out;
}

}  // namespace

void start_shadow_maps(const scene& s) {
  if (!s.shadows || !s.shadow_data || !s.shadow_data->lineage) return;
  std::lock_guard line(s.shadow_data->lineage->mutex);
  if (s.shadow_data->lineage->latest && !s.shadow_data->lineage->latest->matches(s))
    want_maps(s, *s.shadow_data->lineage);
}

maps_for_frame shadow_maps_of(const scene& s, bool parallel) {
  if (!s.shadow_data) return {shadow_maps::build(s, parallel), true};
  // One frame builds; frames of the same scene on other threads wait for it
  // rather than build the same maps twice.
  shadow_slot& slot = *s.shadow_data;
  std::lock_guard lock(slot.mutex);
  if (slot.maps && slot.maps->matches(s)) return shown(slot, slot.maps, true);
  if (slot.lineage && parallel) {
    std::lock_guard line(slot.lineage->mutex);
    const auto& latest = slot.lineage->latest;
    if (latest && latest->matches(s)) slot.maps = latest;
  }
  if (slot.maps && slot.maps->matches(s)) return shown(slot, slot.maps, true);
  if (slot.lineage && parallel) {
    std::lock_guard line(slot.lineage->mutex);
    const auto& latest = slot.lineage->latest;
    if (latest) {
      want_maps(s, *slot.lineage);
      return shown(slot, latest, false, /*locked=*/true);
    }
  }
  slot.maps = shadow_maps::build(s, parallel);
  if (slot.lineage) {
    std::lock_guard line(slot.lineage->mutex);
    slot.lineage->latest = slot.maps;
  }
  return shown(slot, slot.maps, true);
}

}  // namespace roomcast::render
