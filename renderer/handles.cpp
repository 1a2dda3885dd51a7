#include "renderer/handles.hpp"

#include <algorithm>
#include <cmath>

#include <glm/geometric.hpp>
#include <glm/gtc/matrix_transform.hpp>
#include <glm/mat4x4.hpp>
#include <glm/trigonometric.hpp>
#include <glm/vec2.hpp>

#include "renderer/transform.hpp"

namespace roomcast::render {
namespace {

struct rgb {
  std::uint8_t r, g, b;
};
constexpr rgb axis_colors[3] = {{230, 54, 54}, {92, 200, 62}, {56, 112, 240}};
constexpr rgb centre_color = {225, 225, 225};
constexpr rgb rim_color = {20, 20, 20};

// Share of the view's height an arrow spans, and the light marker's size.
constexpr double handle_share = 0.16;
constexpr double marker_radius_m = 0.08;

// Pixels: line half-widths, arrow heads, boxes, and the shortest axis still drawn
// (one pointing at the camera cannot be dragged along the screen).
constexpr double shaft_px = 2.5, ring_px = 2.0, head_px = 6.5, box_px = 5.0, centre_px = 7.0;
constexpr double min_axis_px = 6.0;
constexpr int ring_segments = 64;

// Projects world points to pixels as the rasterizer does
// (x = (ndc.x / 2 + 1/2) w, y = (1/2 - ndc.y / 2) h).
struct projector {
  glm::dmat4 pv;
  int w, h;
  std::optional<glm::dvec2> operator()(const glm::dvec3& p) const {
    const glm::dvec4 c = pv * glm::dvec4(p, 1.0);
    if (c.w < near_plane) return std::nullopt;
    return glm::dvec2((c.x / c.w * 0.5 + 0.5) * w, (0.5 - c.y / c.w * 0.5) * h);
  }
};

projector projector_for(const image& frame, const camera& cam, double fov_deg) {
  const double aspect = double(frame.width) / double(frame.height);
  return {projection_matrix(fov_deg, aspect) * view_matrix(cam), frame.width, frame.height};
}

// Writes pixels (with their id); `alpha` < 256 blends the colour over the frame.
struct painter {
  image& frame;
  std::span<std::uint32_t> ids;
  rgb color{};
  std::uint32_t id = 0;
  int alpha = 256;

  void put(int x, int y) const {
    std::uint8_t* p = frame.pixel(x, y);
    const auto mix = [&](std::uint8_t from, std::uint8_t to) {
      return std::uint8_t((int(from) * (256 - alpha) + int(to) * alpha + 128) >> 8);
    };
    p[0] = mix(p[0], color.r);
    p[1] = mix(p[1], color.g);
    p[2] = mix(p[2], color.b);
    ids[std::size_t(y) * std::size_t(frame.width) + std::size_t(x)] = id;
  }
  // Every pixel of the box [lo, hi] whose centre passes `inside`.
  template <class F>
  void fill(glm::dvec2 lo, glm::dvec2 hi, F inside) const {
    const int x0 = std::max(0, int(std::floor(lo.x))), x1 = std::min(frame.width - 1, int(std::ceil(hi.x)));
    const int y0 = std::max(0, int(std::floor(lo.y))), y1 = std::min(frame.height - 1, int(std::ceil(hi.y)));
    for (int y = y0; y <= y1; ++y)
      for (int x = x0; x <= x1; ++x)
        if (inside(glm::dvec2(x + 0.5, y + 0.5))) put(x, y);
  }
  void capsule(glm::dvec2 a, glm::dvec2 b, double r) const {
    const glm::dvec2 ab = b - a;
    const double len2 = std::max(glm::dot(ab, ab), 1e-12);
    fill(glm::min(a, b) - r, glm::max(a, b) + r, [&](glm::dvec2 p) {
      const double t = std::clamp(glm::dot(p - a, ab) / len2, 0.0, 1.0);
      const glm::dvec2 d = p - (a + ab * t);
      return glm::dot(d, d) <= r * r;
    });
  }
  void disc(glm::dvec2 c, double r) const { capsule(c, c, r); }
  void square(glm::dvec2 c, double half) const {
    fill(c - half, c + half, [](glm::dvec2) { return true; });
  }
  // A convex polygon in either winding.
  void convex(std::span<const glm::dvec2> pts) const {
    glm::dvec2 lo = pts[0], hi = pts[0];
    for (const auto& p : pts) lo = glm::min(lo, p), hi = glm::max(hi, p);
    fill(lo, hi, [&](glm::dvec2 p) {
      int sign = 0;
      for (std::size_t i = 0; i < pts.size(); ++i) {
        const glm::dvec2 a = pts[i], b = pts[(i + 1) % pts.size()];
        const double e = (b.x - a.x) * (p.y - a.y) - (b.y - a.y) * (p.x - a.x);
        const int s = e > 0 ? 1 : e < 0 ? -1 : 0;
        if (s != 0 && sign != 0 && s != sign) return false;
        if (s != 0) sign = s;
      }
      return true;
    });
  }
};

glm::dvec2 perpendicular(glm::dvec2 d) {
  return glm::dvec2(-d.y, d.x) / std::max(glm::length(d), 1e-12);
}

// The plane squares of translate, translucent so the scene shows through;
// each in the colour of the axis it does not move.
void draw_planes(const painter& base, const projector& at, const handle_set& h, double len) {
  static constexpr int planes[3][3] = {{0, 1, 2}, {1, 2, 0}, {0, 2, 1}};  // xy, yz, xz; normal last
  static constexpr handle_axis names[3] = {handle_axis::xy, handle_axis::yz, handle_axis::xz};
  for (int i = 0; i < 3; ++i) {
    const glm::dvec3 a = h.axes[std::size_t(planes[i][0])], b = h.axes[std::size_t(planes[i][1])];
    const double s0 = 0.22 * len, s1 = 0.42 * len;
    const glm::dvec3 corners[4] = {h.centre + a * s0 + b * s0, h.centre + a * s1 + b * s0,
                                   h.centre + a * s1 + b * s1, h.centre + a * s0 + b * s1};
    glm::dvec2 pts[4];
    bool seen = true;
    for (int k = 0; k < 4 && seen; ++k)
      if (auto p = at(corners[k]))
        pts[k] = *p;
      else
        seen = false;
    if (!seen) continue;
    painter p = base;
    p.color = axis_colors[planes[i][2]];
    p.alpha = 150;
    p.id = handle_id(handle_kind::translate, names[i]);
    p.convex(pts);
  }
}

// The axis lines of translate (arrow heads) and scale (boxes at the ends).
void draw_axes(const painter& base, const projector& at, const handle_set& h, double len, glm::dvec2 c) {
  for (int i = 0; i < 3; ++i) {
    const auto tip = at(h.centre + h.axes[std::size_t(i)] * len);
    if (!tip || glm::length(*tip - c) < min_axis_px) continue;
    painter p = base;
    p.color = axis_colors[i];
    p.id = handle_id(h.kind, handle_axis(i));
    const glm::dvec2 d = *tip - c;
    if (h.kind == handle_kind::translate) {
      const glm::dvec2 neck = *tip - glm::normalize(d) * std::min(3.0 * head_px, 0.4 * glm::length(d));
      p.capsule(c, neck, shaft_px);
      const glm::dvec2 side = perpendicular(d) * head_px;
      const glm::dvec2 head[3] = {*tip, neck + side, neck - side};
      p.convex(head);
    } else {
      p.capsule(c, *tip, shaft_px);
      p.square(*tip, box_px);
    }
  }
}

void draw_rings(const painter& base, const projector& at, const handle_set& h, double len) {
  for (int i = 0; i < 3; ++i) {
    const glm::dvec3 a = h.axes[std::size_t(i)];
    const glm::dvec3 helper = std::fabs(a.x) < 0.9 ? glm::dvec3(1, 0, 0) : glm::dvec3(0, 1, 0);
    const glm::dvec3 u = glm::normalize(glm::cross(a, helper)), v = glm::cross(a, u);
    painter p = base;
    p.color = axis_colors[i];
    p.id = handle_id(handle_kind::rotate, handle_axis(i));
    std::optional<glm::dvec2> prev;
    for (int k = 0; k <= ring_segments; ++k) {
      const double t = 2.0 * M_PI * k / ring_segments;
      const auto q = at(h.centre + (u * std::cos(t) + v * std::sin(t)) * len);
      if (q && prev) p.capsule(*prev, *q, ring_px);
      prev = q;
    }
  }
}

}  // namespace

std::string_view to_string(handle_kind kind) {
  static constexpr std::string_view names[] = {"none", "translate", "rotate", "scale"};
  return names[std::size_t(kind)];
}

std::string_view to_string(handle_axis axis) {
  static constexpr std::string_view names[] = {"x", "y", "z", "xy", "yz", "xz", "xyz"};
  return names[std::size_t(axis)];
}

std::optional<handle_kind> parse_handle_kind(std::string_view name) {
  for (handle_kind k : {handle_kind::none, handle_kind::translate, handle_kind::rotate, handle_kind::scale})
    if (to_string(k) == name) return k;
  return std::nullopt;
}

std::array<glm::dvec3, 3> handle_axes(handle_kind kind, const glm::dvec3& rotation) {
  const glm::dmat4 rz = glm::rotate(glm::dmat4(1.0), glm::radians(rotation.z), glm::dvec3(0, 0, 1));
  const glm::dmat4 ry = glm::rotate(glm::dmat4(1.0), glm::radians(rotation.y), glm::dvec3(0, 1, 0));
  const glm::dmat4 rx = glm::rotate(glm::dmat4(1.0), glm::radians(rotation.x), glm::dvec3(1, 0, 0));
  const auto turn = [](const glm::dmat4& m, glm::dvec3 v) {
    return glm::normalize(glm::dvec3(m * glm::dvec4(v, 0)));
  };
  const glm::dvec3 ex(1, 0, 0), ey(0, 1, 0), ez(0, 0, 1);
  if (kind == handle_kind::rotate) return {turn(rz * ry, ex), turn(rz, ey), ez};
  if (kind == handle_kind::scale) {
    const glm::dmat4 r = rz * ry * rx;
    return {turn(r, ex), turn(r, ey), turn(r, ez)};
  }
  return {ex, ey, ez};
}

std::uint32_t handle_id(handle_kind kind, handle_axis axis) {
  return handle_id_bit | (std::uint32_t(kind) << 4) | std::uint32_t(axis);
}

std::optional<std::pair<handle_kind, handle_axis>> handle_of(std::uint32_t id) {
  if ((id & ~0xffu) != handle_id_bit) return std::nullopt;
  const std::uint32_t kind = (id >> 4) & 0xf, axis = id & 0xf;
  if (kind < 1 || kind > 3 || axis > std::uint32_t(handle_axis::xyz)) return std::nullopt;
  return std::pair{handle_kind(kind), handle_axis(axis)};
}

double handle_length(const camera& cam, double fov_deg, const glm::dvec3& centre) {
  const double depth = glm::dot(centre - glm::dvec3(cam.position), camera_forward(cam));
  if (depth < near_plane) return 0.0;
  return handle_share * 2.0 * depth * std::tan(glm::radians(fov_deg) / 2.0);
}

void draw_light_markers(image& frame, std::span<std::uint32_t> ids, const camera& cam, double fov_deg,
                        std::span<const light_marker> lights) {
  if (ids.size() != frame.pixel_count() || frame.width <= 0 || frame.height <= 0) return;
  const projector at = projector_for(frame, cam, fov_deg);
  const glm::dvec3 forward = camera_forward(cam);
  const double px_per_m = frame.height / (2.0 * std::tan(glm::radians(fov_deg) / 2.0));
  for (const light_marker& l : lights) {
    const auto c = at(l.position);
    if (!c) continue;
    const double depth = glm::dot(l.position - glm::dvec3(cam.position), forward);
    // Far lights stay big enough to see and pick; near ones do not fill the view.
    const double r = std::clamp(marker_radius_m * px_per_m / depth, 4.0, 16.0);
    painter p{frame, ids, rim_color, l.id, 256};
    p.disc(*c, r + 1.5);
    p.color = {l.r, l.g, l.b};
    p.disc(*c, r);
  }
}

void draw_handles(image& frame, std::span<std::uint32_t> ids, const camera& cam, double fov_deg,
                  const handle_set& h) {
  if (h.kind == handle_kind::none || ids.size() != frame.pixel_count() || frame.width <= 0 ||
      frame.height <= 0)
    return;
  const double len = handle_length(cam, fov_deg, h.centre);
  const projector at = projector_for(frame, cam, fov_deg);
  const auto c = at(h.centre);
  if (len <= 0 || !c) return;
  const painter base{frame, ids, {}, 0, 256};
  if (h.kind == handle_kind::translate) draw_planes(base, at, h, len);
  if (h.kind == handle_kind::rotate) {
    draw_rings(base, at, h, len);
    return;
  }
  draw_axes(base, at, h, len, *c);
  if (h.kind == handle_kind::scale) {
    painter p = base;
    p.color = centre_color;
    p.id = handle_id(handle_kind::scale, handle_axis::xyz);
    p.square(*c, centre_px);
  }
}

}  // namespace roomcast::render
