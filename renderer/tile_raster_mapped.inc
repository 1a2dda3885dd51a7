// The textured path of the tile kernels (docs/rendering.md "Textures on
// models"), included by tile_raster_kernels.inc inside its namespace, once
// per instruction set: it uses that file's lanes, edges, planes and block
// walk. Every step is a lane-wise float operation in a fixed order (no
// contraction) or an integer one, so both instruction sets give the same pixels.

namespace {

// A texture's levels as the sampler reads them.
struct mip_view {
  const std::int32_t* texels;
  std::int32_t offset[32];  // where each level starts in `texels`
  int count;
  std::int32_t width0, height0;
  bool clamp;  // clamp to the edge instead of repeating (tests only, see texture::wrap)
};

mip_view view_of(const texture& tex) {
  mip_view m;
  m.texels = reinterpret_cast<const std::int32_t*>(tex.texels.data());
  // Sizes below 2^31 halve to 1 in at most 32 levels.
  m.count = int(std::min<std::size_t>(tex.levels.size(), 32));
  for (int l = 0; l < m.count; ++l) m.offset[l] = tex.levels[std::size_t(l)].offset;
  m.width0 = tex.width();
  m.height0 = tex.height();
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

// One axis of a bilinear lookup in a level of n texels: the two texel indices
// and the weight of the second, per lane, wrapped (or clamped) into range.
struct axis {
  v8i i0, i1;
  v8f a;
};

inline axis axis_of(v8f c, v8i n, bool clamp) {
  if (clamp) {
    c = c < 0.0f ? splat(0.0f) : c;
    c = c > 1.0f ? splat(1.0f) : c;
  } else {
    c = c - to_float(floor_int(c));  // in [0, 1]
  }
  const v8f x = c * to_float(n) - 0.5f;  // texel centres at i + 0.5
  axis r;
  r.i0 = floor_int(x);  // in [-1, n - 1]
  r.a = x - to_float(r.i0);
  r.i1 = r.i0 + 1;  // in [0, n]
  if (clamp) {
    r.i0 = r.i0 < 0 ? splat(0) : r.i0;
    r.i1 = r.i1 > n - 1 ? n - 1 : r.i1;
  } else {
    r.i0 = r.i0 < 0 ? n - 1 : r.i0;
    r.i1 = r.i1 >= n ? r.i1 - n : r.i1;
  }
  return r;
}

// Channels of texels, per lane, two to a lane's 32 bits (R | B << 16 and
// G | A << 16), so that one 16-bit multiply weighs four channels of two pixels.
struct texel_pairs {
  v8i rb, ga;
};

using v16u = std::uint16_t __attribute__((vector_size(32)));

inline texel_pairs split(v8i t) {
  return {t & 0x00ff00ff, (t >> 8) & 0x00ff00ff};
}

// (a (256 - w) + b w + 128) >> 8 per 16-bit channel, w in 0..256 per lane:
// at most 255 x 256 + 128 before the shift, so no channel reaches the next.
inline v8i lerp_pairs(v8i a, v8i b, v8i w) {
  const v8i iw = 256 - w;
  const v16u wide_w = __builtin_bit_cast(v16u, w | (w << 16));
  const v16u wide_iw = __builtin_bit_cast(v16u, iw | (iw << 16));
  const v16u sum =
      __builtin_bit_cast(v16u, a) * wide_iw + __builtin_bit_cast(v16u, b) * wide_w + std::uint16_t(128);
  return __builtin_bit_cast(v8i, v16u(sum >> 8));
}

inline texel_pairs lerp(const texel_pairs& a, const texel_pairs& b, v8i w) {
  return {lerp_pairs(a.rb, b.rb, w), lerp_pairs(a.ga, b.ga, w)};
}

// A weight in [0, 1] as 0..256.
inline v8i weight_of(v8f a) {
  return __builtin_convertvector(a * 256.0f + 0.5f, v8i);
}

// Filtered channels, 0..255, per lane.
struct rgb_lanes {
  v8f r, g, b;
};

// Bilinear sample of level d (per lane) at (u, v), in 8-bit fixed point as
// llvmpipe filters 8-bit textures: weights of 1/256, each lerp rounded.
inline texel_pairs sample_level(const mip_view& m, v8i d, v8f u, v8f v) {
  v8i w = splat(m.width0) >> d, h = splat(m.height0) >> d;
  w = w < 1 ? splat(1) : w;
  h = h < 1 ? splat(1) : h;
  const axis x = axis_of(u, w, m.clamp), y = axis_of(v, h, m.clamp);
  const v8i start = gather(m.offset, d);
  const v8i row0 = start + y.i0 * w, row1 = start + y.i1 * w;
  const v8i t00 = gather(m.texels, row0 + x.i0), t10 = gather(m.texels, row0 + x.i1);
  const v8i t01 = gather(m.texels, row1 + x.i0), t11 = gather(m.texels, row1 + x.i1);
  const v8i wx = weight_of(x.a);
  const texel_pairs near_row = lerp(split(t00), split(t10), wx), far_row = lerp(split(t01), split(t11), wx);
  return lerp(near_row, far_row, weight_of(y.a));
}

// GL_LINEAR_MIPMAP_LINEAR: level 0 for a level of detail of 0 or less (and
// NaN), the last level from there on, else the two levels around it blended.
inline rgb_lanes sample_trilinear(const mip_view& m, v8f lambda, v8f u, v8f v) {
  const float top = float(m.count - 1);
  v8f lod = lambda > 0.0f ? lambda : splat(0.0f);
  lod = lod < top ? lod : splat(top);
  const v8i d1 = floor_int(lod);
  const v8i f = weight_of(lod - to_float(d1));
  texel_pairs c = sample_level(m, d1, u, v);
  // Where no lane blends the result is c exactly, so this changes no pixel.
  if (any_lane(f > 0)) {
    v8i d2 = d1 + 1;
    d2 = d2 > m.count - 1 ? splat(m.count - 1) : d2;
    c = lerp(c, sample_level(m, d2, u, v), f);
  }
  return {to_float(c.rb & 0xffff), to_float(c.ga & 0xffff), to_float(c.rb >> 16)};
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
  const v8f ones = splat(1.0f);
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
        // The light is clamped before the texel multiplies it: a shadowed
        // frame's corners are not (docs/rendering.md "Shadows").
        const auto light = [&](const plane& p) {
          const v8f c = at(p, fy) * w[r];
          return c < ones ? c : ones;
        };
        const v8i rgb = pack_rgb(light(p_r) * (texel.r * inv_255), light(p_g) * (texel.g * inv_255),
                                 light(p_b) * (texel.b * inv_255));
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
