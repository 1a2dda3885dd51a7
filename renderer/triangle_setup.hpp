#pragma once

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <iterator>
#include <utility>
#include <vector>

#include <glm/vec4.hpp>

#include "renderer/clipper.hpp"
#include "renderer/raster_types.hpp"
#include "renderer/transform.hpp"
#include "renderer/vertex_stage.hpp"

namespace roomcast::render::detail {

// Triangle setup's common steps, for models (rasterizer.cpp) and sprites
// (sprite_setup.cpp) alike: snapping, clipping, placing a triangle on the
// tiles with the winding the edge functions want, and binning it. Inline:
// they run once or more per triangle, most of them rejected within a few
// instructions.

// The frame's window: its size, its tiles, the clip bounds (with the guard
// band) and the scale that snaps clip-space points to sub-pixels.
struct viewport {
  int width, height, tiles_x, tiles_y;
  clip_bounds bounds;
  float snap_x, snap_y;  // half the window in sub-pixels
};

inline viewport make_viewport(int width, int height) {
  viewport vp;
  vp.width = width;
  vp.height = height;
  vp.tiles_x = (width + tile_size - 1) / tile_size;
  vp.tiles_y = (height + tile_size - 1) / tile_size;
  // Guard band: snapped coordinates stay within +-2^14 pixels of the centre,
  // which keeps edge functions exact in 64 bits.
  constexpr float guard_pixels = 8192.0f;
  vp.bounds = {float(near_plane), float(far_plane), guard_pixels / (0.5f * float(width)),
               guard_pixels / (0.5f * float(height))};
  vp.snap_x = 0.5f * float(width) * float(subpixel_one);
  vp.snap_y = 0.5f * float(height) * float(subpixel_one);
  return vp;
}

// Where a snapped triangle lands on the screen: the tiles [tx0, tx1] x
// [ty0, ty1] (inclusive) it may touch, the side it shows, and the vertex
// order that winds it positive for the edge functions.
struct placement {
  int tx0, ty0, tx1, ty1;
  bool front;
  const int* order;  // vertex k of the wound triangle is vertex order[k]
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
  // The triangle touches the tiles of `p`.
  void add(std::uint32_t triangle, const placement& p, int tiles_x) {
    for (int ty = p.ty0; ty <= p.ty1; ++ty)
      for (int tx = p.tx0; tx <= p.tx1; ++tx) {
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

// A clipped point's snapped window position in this viewport; false for one
// that has none (see snap_clipped).
inline bool snap(const glm::vec4& clip, const viewport& vp, std::int32_t& sx, std::int32_t& sy,
                 float& inv_w) {
  return snap_clipped(clip, vp.snap_x, vp.snap_y, sx, sy, inv_w);
}

// Whether any pixel centre of the screen can lie in the snapped bounds; if
// so, the range of tiles they touch.
inline bool tile_range(const std::int32_t* x, const std::int32_t* y, const viewport& vp, int& tx0, int& ty0,
                       int& tx1, int& ty1) {
  const int one = subpixel_one, half = one / 2;
  const std::int64_t min_x = std::min({x[0], x[1], x[2]}), max_x = std::max({x[0], x[1], x[2]});
  const std::int64_t min_y = std::min({y[0], y[1], y[2]}), max_y = std::max({y[0], y[1], y[2]});
  const int px0 = std::max<int>(0, int((min_x - half + one - 1) >> subpixel_bits));
  const int py0 = std::max<int>(0, int((min_y - half + one - 1) >> subpixel_bits));
  const int px1 = std::min<int>(vp.width - 1, int((max_x - half) >> subpixel_bits));
  const int py1 = std::min<int>(vp.height - 1, int((max_y - half) >> subpixel_bits));
  if (px0 > px1 || py0 > py1) return false;
  tx0 = px0 / tile_size;
  ty0 = py0 / tile_size;
  tx1 = px1 / tile_size;
  ty1 = py1 / tile_size;
  return true;
}

// Places a triangle of snapped vertices, for models and sprites alike; false
// for one that covers no pixel centre or has no area.
[[gnu::always_inline]] inline bool place_triangle(const std::int32_t (&x)[3], const std::int32_t (&y)[3],
                                                  const viewport& vp, placement& p) {
  // Most triangles of a dense mesh far away cover no pixel centre: that test first.
  if (!tile_range(x, y, vp, p.tx0, p.ty0, p.tx1, p.ty1)) return false;
  const std::int64_t area = (std::int64_t(x[1]) - x[0]) * (std::int64_t(y[2]) - y[0]) -
                            (std::int64_t(y[1]) - y[0]) * (std::int64_t(x[2]) - x[0]);
  if (area == 0) return false;
  // Counter-clockwise in y-up device coordinates is clockwise in y-down window
  // coordinates, where the area above is then negative: that is the front.
  p.front = area < 0;
  static constexpr int order_front[3] = {0, 2, 1};
  static constexpr int order_back[3] = {0, 1, 2};
  p.order = p.front ? order_front : order_back;
  return true;
}

// Adds a set-up triangle to `list` and its tiles to `bins`.
template <class Triangle>
[[gnu::always_inline]] inline void keep_triangle(std::vector<Triangle>& list, tile_bins& bins,
                                                 const Triangle& t, const placement& p, const viewport& vp) {
  const auto index = std::uint32_t(list.size());
  list.push_back(t);
  bins.add(index, p, vp.tiles_x);
}

// Clips a triangle against `planes` (none: it is kept whole), snaps what is
// left and calls emit(x, y, inv_w, attr) for each triangle of its fan, attr[k]
// pointing at vertex k's attributes. A fan keeps the polygon's winding in
// every triangle.
template <class Emit>
void clip_and_emit(const clip_vertex (&in)[3], std::uint32_t planes, const viewport& vp, Emit&& emit) {
  clip_vertex poly[max_clipped_vertices];
  int n = 3;
  if (planes)
    n = clip_triangle(in, planes, vp.bounds, poly);
  else
    std::copy(std::begin(in), std::end(in), poly);
  if (n < 3) return;
  // A vertex far beyond float range (an OBJ coordinate near 1e38) leaves an
  // infinite or undefined point here: there is nothing to place.
  for (int k = 0; k < n; ++k)
    if (!std::isfinite(poly[k].pos.x) || !std::isfinite(poly[k].pos.y) || !std::isfinite(poly[k].pos.w))
      return;
  std::int32_t px[max_clipped_vertices], py[max_clipped_vertices];
  float piw[max_clipped_vertices];
  for (int k = 0; k < n; ++k)
    if (!snap(poly[k].pos, vp, px[k], py[k], piw[k])) return;
  for (int k = 1; k + 1 < n; ++k) {
    const std::int32_t x[3] = {px[0], px[k], px[k + 1]};
    const std::int32_t y[3] = {py[0], py[k], py[k + 1]};
    const float iw[3] = {piw[0], piw[k], piw[k + 1]};
    const float* const attr[3] = {poly[0].attr.data(), poly[k].attr.data(), poly[k + 1].attr.data()};
    emit(x, y, iw, attr);
  }
}

}  // namespace roomcast::render::detail
