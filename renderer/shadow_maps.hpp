#pragma once

#include <cstddef>
#include <cstdint>
#include <memory>
#include <vector>

#include <glm/vec3.hpp>

#include "renderer/scene.hpp"

namespace roomcast::render {

// The slack of every depth comparison (docs/renderer.md "Shadows"): building
// the maps, classifying triangles against them and looking them up (scalar
// or in lanes) must agree on it.
namespace shadow_rules {
// docs/rendering.md "Shadows": hits closer than this to the lit point, or to
// the light, do not count.
inline constexpr float self_distance = 0.02f;
// How far, in texels, a looked-up point moves off its surface (see sees_light).
inline constexpr float normal_offset = 1.5f;
// The slack a depth comparison allows: the self distance of the rules, plus
// how far the surface's depth can change within the texel it falls in.
inline float bias_for(float texel_world, float cos_theta) {
  const float c = cos_theta < 0.1f ? 0.1f : (cos_theta > 1.0f ? 1.0f : cos_theta);
  return self_distance + texel_world * __builtin_sqrtf(1.0f - c * c) / c;
}
}  // namespace shadow_rules

// How finely shadow maps sample the scene. The defaults keep a shadow's edge
// within a pixel or two of the exact one at room distances and the maps of a
// level with a handful of lights well under 64 MiB.
struct shadow_map_settings {
  int cube_size = 512;                               // texels along a cube face's edge, per point light
  int sun_size = 2048;                               // texels along the sun map's edge
  std::size_t budget_bytes = std::size_t(48) << 20;  // cube faces shrink to stay within it
};

// The shadow maps of one scene (docs/renderer.md "Shadows"): per point light a
// cube of six faces holding, per texel, the nearest casting surface's depth
// along the face's axis; for the sun an orthographic map over the casting
// geometry holding the depth along the sun's direction of the first surface
// its light meets. Immutable once built; shared by every frame of the scene
// (through its shadow_slot) until a light or a casting model changes.
class shadow_maps {
 public:
  // Builds the maps of `s`; `parallel`: faces and lights on the caller's task
  // arena, else on the calling thread.
  static std::shared_ptr<const shadow_maps> build(const scene& s, bool parallel,
                                                  const shadow_map_settings& settings = {});

  // Whether these are the maps of `s`: the same point light positions, sun
  // direction and models that cast or receive (mesh, placement, casting), in
  // the same order.
  bool matches(const scene& s) const;

  // What a light does to the whole of one receiving triangle, found when the
  // maps are built by comparing the maps with the triangle's plane over every
  // texel it may look up: so that most pixels need no lookup at all.
  enum class coverage : std::uint8_t { lit, shadowed, mixed };
  // Per light (the point lights, then the sun) for triangle `t` of the
  // scene's model `model` whose mesh is `geometry`; null for a model that
  // did not receive shadows or had another mesh when the maps were built.
  const coverage* coverage_of(std::size_t model, const mesh* geometry, std::uint32_t t) const {
    if (model >= coverage_start_.size() || coverage_start_[model] == no_coverage ||
        coverage_mesh_[model] != geometry)
      return nullptr;
    return coverage_.data() + coverage_start_[model] + std::size_t(t) * (cubes_.size() + 1);
  }

  // Whether point `p`, on a surface whose unit normal on the light's side is
  // `normal`, sees point light `light`.
  bool sees_light(std::size_t light, const glm::vec3& p, const glm::vec3& normal) const;
  // The same for the sun.
  bool sees_sun(const glm::vec3& p, const glm::vec3& normal) const;

  std::size_t light_count() const { return cubes_.size(); }
  std::size_t bytes() const;

  struct cube {
    glm::vec3 position;
    int size;
    std::vector<float> depth;                 // 6 faces of size x size, +X -X +Y -Y +Z -Z
    std::vector<float> block_min, block_max;  // per face, per 8 x 8 texels
  };
  struct sun_map {
    bool present = false;
    glm::vec3 travel{0.0f, -1.0f, 0.0f}, u_axis{1.0f, 0.0f, 0.0f}, v_axis{0.0f, 0.0f, 1.0f};
    float u0 = 0.0f, v0 = 0.0f, texel = 1.0f;  // world units per texel
    float d0 = 0.0f;  // depth is measured from here, so that every caster's is positive
    int size = 0;
    std::vector<float> depth;                 // along `travel`; +infinity where nothing casts
    std::vector<float> block_min, block_max;  // per 8 x 8 texels
  };
  const cube& cube_of(std::size_t light) const { return cubes_[light]; }
  const sun_map& sun() const { return sun_; }

  // What the maps were built from, for matches().
  struct model_key {
    const mesh* geometry;
    glm::vec3 position, rotation, scale;
    pivot_mode pivot;
    bool casts;
    bool operator==(const model_key&) const = default;
  };

 private:
  static constexpr std::size_t no_coverage = ~std::size_t(0);
  void block_ranges(bool parallel);
  void classify(const scene& s, bool parallel);

  std::vector<cube> cubes_;
  sun_map sun_;
  std::vector<std::size_t> coverage_start_;  // per scene model
  std::vector<const mesh*> coverage_mesh_;   // per scene model
  std::vector<coverage> coverage_;
  std::vector<model_key> models_;
  std::vector<glm::vec3> light_positions_;
  glm::vec3 sun_direction_{0.0f};
  bool has_sun_ = false;
};

// The maps to draw `s` with, from its shadow_slot: its own, built on the
// calling thread's arena (see shadow_maps::build) when there are none yet or
// they no longer match; or, for a scene of a lineage whose maps are being
// built in the background (`parallel` only), the lineage's latest, which are
// another scene's: `exact` says which.
struct maps_for_frame {
  std::shared_ptr<const shadow_maps> maps;
  bool exact = true;
};
maps_for_frame shadow_maps_of(const scene& s, bool parallel);

}  // namespace roomcast::render
