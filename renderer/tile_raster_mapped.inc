// The textured path of the tile kernels (docs/rendering.md "Textures on
// models"), included by tile_raster_kernels.inc inside its namespace, once
// per instruction set: it uses that file's lanes, edges, planes and block
// walk. Every step is a lane-wise float operation in a fixed order (no
// contraction) or an integer one, so both instruction sets give the same pixels.

namespace {

// A texture's levels as the sampler reads them.
struct mip_view {
  const std::int32_t* texels;
  // Per level (at most 32: sizes below 2^31 halve to 1 in fewer): where it
  // starts in `texels`, its size and its row stride (texture::level).
  std::int32_t offset[32], width[32], height[32], stride[32];
  int count;
  bool clamp;  // clamp to the edge instead of repeating (tests only, see texture::wrap)
};

mip_view view_of(const texture& tex) {
  mip_view m;
  m.texels = reinterpret_cast<const std::int32_t*>(tex.texels.data());
  m.count = int(std::min<std::size_t>(tex.levels.size(), 32));
  for (int l = 0; l < m.count; ++l) {
    const texture::level& level = tex.levels[std::size_t(l)];
    m.offset[l] = level.offset;
    m.width[l] = level.width;
    m.height[l] = level.height;
    m.stride[l] = level.stride();
  }
  m.clamp = tex.wrap == texture::wrap_mode::clamp_to_edge;
  return m;
}

// base[index] per lane: one gather instruction with AVX2, else lane by lane
// (the same values either way).
inline v8i gather(const std::int32_t* base, v8i index) {
#if defined(__AVX2__)
  return __builtin_bit_cast(
      v8i, _mm256_i32gather_epi32(reinterpret_cast<const int*>(base), __builtin_bit_cast(__m256i, index), 4));
#else
  v8i out;
  for (int i = 0; i < 8; ++i) out[i] = base[index[i]];
  return out;
#endif
}

// base[index] and base[index + 1] per lane: with AVX2 two gathers of four
// 64-bit values (half the elements of two 32-bit gathers, which is what a
// gather's time goes with), else lane by lane.
struct texel_pair {
  v8i first, second;
};

inline texel_pair gather_pairs(const std::int32_t* base, v8i index) {
#if defined(__AVX2__)
  const __m256i i = __builtin_bit_cast(__m256i, index);
  const auto* b = reinterpret_cast<const long long*>(base);
  const v8i lo = __builtin_bit_cast(v8i, _mm256_i32gather_epi64(b, _mm256_castsi256_si128(i), 4));
  const v8i hi = __builtin_bit_cast(v8i, _mm256_i32gather_epi64(b, _mm256_extracti128_si256(i, 1), 4));
  return {__builtin_shufflevector(lo, hi, 0, 2, 4, 6, 8, 10, 12, 14),
          __builtin_shufflevector(lo, hi, 1, 3, 5, 7, 9, 11, 13, 15)};
#else
  texel_pair out;
  for (int k = 0; k < 8; ++k) {
    out.first[k] = base[index[k]];
    out.second[k] = base[index[k] + 1];
  }
  return out;
#endif
}

// floor(x) per lane; x must lie well within the int32 range.
inline v8i floor_int(v8f x) {
  v8i i = __builtin_convertvector(x, v8i);   // toward zero
  i += __builtin_convertvector(i, v8f) > x;  // -1 where that rounded up
  return i;
}

inline v8f to_float(v8i i) {
  return __builtin_convertvector(i, v8f);
}

// A texture coordinate made safe to sample with: NaN becomes 0, and the value
// is kept within +-2^22, where a float still has a fractional bit, so the
// conversions below stay in range. Only the fractional part counts (repeat),
// and beyond 2^22 a float has none left to lose.
inline v8f tame(v8f x) {
  constexpr float limit = 4194304.0f;
  x = x == x ? x : splat(0.0f);
  x = x < -limit ? splat(-limit) : x;
  return x > limit ? splat(limit) : x;
}

// A coordinate wrapped (or clamped) into [0, 1], as every level samples it.
// Always inlined: a 32-byte vector may not be returned from a real call in
// the portable kernels (no AVX there).
[[gnu::always_inline]] inline v8f wrap(v8f c, bool clamp) {
  if (clamp) {
    c = c < 0.0f ? splat(0.0f) : c;
    return c > 1.0f ? splat(1.0f) : c;
  }
  return c - to_float(floor_int(c));
}

// One axis of a bilinear lookup in a level of n texels at a wrapped
// coordinate c: the first texel's index (in [0, n - 1]) and the weight of the
// second, per lane. The second is the next one, repeated (a row's copy of its
// first texel follows its last), so only rows need their index wrapped: i1.
// Clamped to the edge, a lookup beyond the first or last texel centre takes
// that texel with weight 0 for the next, which is the same value.
struct axis {
  v8i i0, i1;
  v8f a;
};

inline axis axis_of(v8f c, v8i n, bool clamp) {
  const v8f x = c * to_float(n) - 0.5f;  // texel centres at i + 0.5
  axis r;
  r.i0 = floor_int(x);  // in [-1, n - 1]
  r.a = x - to_float(r.i0);
  r.i1 = r.i0 + 1;  // in [0, n]
  if (clamp) {
    r.a = (r.i0 < 0) | (r.i1 > n - 1) ? splat(0.0f) : r.a;
    r.i0 = r.i0 < 0 ? splat(0) : r.i0;
    r.i1 = r.i1 > n - 1 ? n - 1 : r.i1;
  } else {
    r.i0 = r.i0 < 0 ? n - 1 : r.i0;
    r.i1 = r.i1 >= n ? r.i1 - n : r.i1;
  }
  return r;
}

// Filtered channels, 0..255, per lane.
struct rgb_lanes {
  v8f r, g, b;
};

// Level d per lane as a lookup reads it.
struct level_lanes {
  v8i start, width, height, stride;
};

// From the scalar tables when every lane is on one level (nearly always: the
// level of detail changes slowly over the screen), else lane by lane.
inline level_lanes level_of(const mip_view& m, v8i d) {
  const std::int32_t d0 = d[0];
  if (!any_lane(d != d0))
    return {splat(m.offset[d0]), splat(m.width[d0]), splat(m.height[d0]), splat(m.stride[d0])};
  return {gather(m.offset, d), gather(m.width, d), gather(m.height, d), gather(m.stride, d)};
}

// Bilinear sample of level d (per lane) at the wrapped coordinates (u, v).
inline rgb_lanes sample_level(const mip_view& m, v8i d, v8f u, v8f v) {
  const level_lanes l = level_of(m, d);
  const axis x = axis_of(u, l.width, m.clamp), y = axis_of(v, l.height, m.clamp);
  const v8i row0 = l.start + y.i0 * l.stride + x.i0, row1 = l.start + y.i1 * l.stride + x.i0;
  const texel_pair near_pair = gather_pairs(m.texels, row0), far_pair = gather_pairs(m.texels, row1);
  const v8i t00 = near_pair.first, t10 = near_pair.second, t01 = far_pair.first, t11 = far_pair.second;
  auto channel = [&](int shift) {
    auto f = [&](v8i t) { return to_float((t >> shift) & 0xff); };
    const v8f near_row = f(t00) + (f(t10) - f(t00)) * x.a;
    const v8f far_row = f(t01) + (f(t11) - f(t01)) * x.a;
    return near_row + (far_row - near_row) * y.a;
  };
  return {channel(0), channel(8), channel(16)};
}

// GL_LINEAR_MIPMAP_LINEAR: level 0 for a level of detail of 0 or less (and
// NaN), the last level from there on, else the two levels around it blended.
inline rgb_lanes sample_trilinear(const mip_view& m, v8f lambda, v8f u, v8f v) {
  const float top = float(m.count - 1);
  v8f lod = lambda > 0.0f ? lambda : splat(0.0f);
  lod = lod < top ? lod : splat(top);
  const v8i d1 = floor_int(lod);
  const v8f f = lod - to_float(d1);
  u = wrap(u, m.clamp);
  v = wrap(v, m.clamp);
  const rgb_lanes c1 = sample_level(m, d1, u, v);
  // Where no lane blends the result is c1 exactly, so this changes no pixel.
  if (!any_lane(f > 0.0f)) return c1;
  v8i d2 = d1 + 1;
  d2 = d2 > m.count - 1 ? splat(m.count - 1) : d2;
  const rgb_lanes c2 = sample_level(m, d2, u, v);
  return {c1.r + (c2.r - c1.r) * f, c1.g + (c2.g - c1.g) * f, c1.b + (c2.b - c1.b) * f};
}

// log2 x for x >= 0 as llvmpipe takes it for the level of detail: the
// exponent plus the mantissa's fraction, a line between powers of two (exact
// at them, at most 0.086 above log2 between).
inline v8f fast_log2(v8f x) {
  const v8i bits = __builtin_bit_cast(v8i, x);
  const v8f exponent = to_float(((bits >> 23) & 0xff) - 127);
  const v8f mantissa = __builtin_bit_cast(v8f, (bits & 0x007fffff) | 0x3f800000);  // in [1, 2)
  return exponent + (mantissa - 1.0f);
}

// The level of detail per lane, one per 2x2 pixel block (lanes 2q and 2q + 1
// of two rows): λ = log2 ρ with ρ the longer of the texel-space derivatives
// along x and y, both taken at the block's top-left pixel, and log2 taken
// of ρ² and halved, as llvmpipe does.
inline v8f quad_lod(const v8f (&u)[2], const v8f (&v)[2], float tw, float th) {
  const v8f u_left = __builtin_shufflevector(u[0], u[0], 0, 0, 2, 2, 4, 4, 6, 6);
  const v8f u_right = __builtin_shufflevector(u[0], u[0], 1, 1, 3, 3, 5, 5, 7, 7);
  const v8f u_below = __builtin_shufflevector(u[1], u[1], 0, 0, 2, 2, 4, 4, 6, 6);
  const v8f v_left = __builtin_shufflevector(v[0], v[0], 0, 0, 2, 2, 4, 4, 6, 6);
  const v8f v_right = __builtin_shufflevector(v[0], v[0], 1, 1, 3, 3, 5, 5, 7, 7);
  const v8f v_below = __builtin_shufflevector(v[1], v[1], 0, 0, 2, 2, 4, 4, 6, 6);
  const v8f dux = (u_right - u_left) * tw, dvx = (v_right - v_left) * th;
  const v8f duy = (u_below - u_left) * tw, dvy = (v_below - v_left) * th;
  const v8f rx = dux * dux + dvx * dvx, ry = duy * duy + dvy * dvy;
  const v8f rho2 = rx > ry ? rx : ry;
  return fast_log2(rho2) * 0.5f;
}

}  // namespace

// Kept whole (about ninety lines), as raster_shaded and for its reason. Rows
// go in pairs, since the level of detail comes from 2x2 pixel blocks.
void raster_mapped(const frame_buffers& fb, pixel_rect tile, const mapped_triangle& t) {
  const shaded_triangle& s = t.shade;
  edge_setup e;
  if (!setup_edges(s.x, s.y, tile, e)) return;
  const int ox = e.x0, oy = e.y0;
  const plane_builder pb(s.x, s.y);
  // Perspective-correct colour and coordinates: each over w, and 1/w, are
  // linear on the screen.
  float rw[3], gw[3], bw[3], uw[3], vw[3];
  for (int k = 0; k < 3; ++k) {
    rw[k] = s.r[k] * s.inv_w[k];
    gw[k] = s.g[k] * s.inv_w[k];
    bw[k] = s.b[k] * s.inv_w[k];
    uw[k] = t.u[k] * s.inv_w[k];
    vw[k] = t.v[k] * s.inv_w[k];
  }
  const plane p_iw = pb.make(s.inv_w, ox, oy), p_r = pb.make(rw, ox, oy), p_g = pb.make(gw, ox, oy),
              p_b = pb.make(bw, ox, oy), p_u = pb.make(uw, ox, oy), p_v = pb.make(vw, ox, oy);
  const texture& tex = *t.texture;
  const mip_view mips = view_of(tex);
  const float tw = float(tex.width()), th = float(tex.height());
  const v8i id = splat(std::int32_t(s.id));
  constexpr float inv_255 = 1.0f / 255.0f;
  // 1/w of pixels outside the triangle, which the derivatives still read, may
  // be zero or negative: this floor keeps their w finite.
  constexpr float min_inv_w = 1e-30f;

  walk_blocks(fb, e, nearest_inv_w(s.inv_w), [&](int bx, int by, bool full, const block_coverage& cov) {
    const v8f fx = lane_offset + float(bx - ox);
    auto at = [&](const plane& p, float fy) { return splat(p.at + p.dy * fy) + fx * p.dx; };
    v8f farthest = splat(std::numeric_limits<float>::infinity());
    for (int j = 0; j < block_size; j += 2) {
      const std::size_t offset[2] = {std::size_t(by + j) * fb.stride + bx,
                                     std::size_t(by + j + 1) * fb.stride + bx};
      v8f iw[2], old_depth[2];
      v8i pass[2];
      for (int r = 0; r < 2; ++r) {
        iw[r] = at(p_iw, float(by + j + r - oy));
        old_depth[r] = load(fb.depth + offset[r]);
        pass[r] = iw[r] > old_depth[r];
        if (!full) pass[r] &= cov.rows[j + r];
      }
      if (!any_lane(pass[0] | pass[1])) {
        for (int r = 0; r < 2; ++r) farthest = farthest < old_depth[r] ? farthest : old_depth[r];
        continue;
      }
      // (u, v) at all sixteen pixels, covered or not: the derivatives need them.
      v8f w[2], u[2], v[2];
      for (int r = 0; r < 2; ++r) {
        const float fy = float(by + j + r - oy);
        w[r] = splat(1.0f) / (iw[r] > min_inv_w ? iw[r] : splat(min_inv_w));
        u[r] = tame(at(p_u, fy) * w[r]);
        v[r] = tame(at(p_v, fy) * w[r]);
      }
      const v8f lambda = quad_lod(u, v, tw, th);
      for (int r = 0; r < 2; ++r) {
        if (!any_lane(pass[r])) {
          farthest = farthest < old_depth[r] ? farthest : old_depth[r];
          continue;
        }
        const float fy = float(by + j + r - oy);
        const rgb_lanes texel = sample_trilinear(mips, lambda, u[r], v[r]);
        const v8i rgb =
            pack_rgb((at(p_r, fy) * w[r]) * (texel.r * inv_255), (at(p_g, fy) * w[r]) * (texel.g * inv_255),
                     (at(p_b, fy) * w[r]) * (texel.b * inv_255));
        const v8f new_depth = pass[r] ? iw[r] : old_depth[r];
        farthest = farthest < new_depth ? farthest : new_depth;
        store(fb.depth + offset[r], new_depth);
        std::uint32_t* color = fb.color + offset[r];
        store(color, pass[r] ? rgb : load(color));
        if (fb.ids) {
          std::uint32_t* ids = fb.ids + offset[r];
          store(ids, pass[r] ? id : load(ids));
        }
      }
    }
    if (fb.block_depth)
      fb.block_depth[std::size_t(by / block_size) * fb.block_stride + bx / block_size] = hmin(farthest);
  });
}
