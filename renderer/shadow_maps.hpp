#pragma once

#include <array>
#include <chrono>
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
  // arena, else on the calling thread. With `before` (an earlier scene's of
  // the same settings), what the change from it did not reach is kept: a
  // light's cube or the sun's map no changed caster reaches is shared, one it
  // reaches is copied and drawn again around the change only, and the
  // classification of an unchanged model is kept for the maps that were
  // shared.
  static std::shared_ptr<const shadow_maps> build(const scene& s, bool parallel,
                                                  const shadow_map_settings& settings = {},
                                                  const shadow_maps* before = nullptr);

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
  // When the snapshot these maps were built from was made (its shadow_slot's).
  std::chrono::steady_clock::time_point source_made() const { return source_made_; }
  std::size_t bytes() const;

  // Depths of a square grid, or of a band of rows of one.
  struct face_grid {
    std::vector<float> depth;                 // rows x size
    std::vector<float> block_min, block_max;  // per 8 x 8 texels
  };
  struct cube {
    glm::vec3 position;
    int size;
    // +X -X +Y -Y +Z -Z; a face no edit reached is shared with the maps before.
    std::array<std::shared_ptr<const face_grid>, 6> faces;
  };
  struct sun_map {
    bool present = false;
    glm::vec3 travel{0.0f, -1.0f, 0.0f}, u_axis{1.0f, 0.0f, 0.0f}, v_axis{0.0f, 0.0f, 1.0f};
    float u0 = 0.0f, v0 = 0.0f, texel = 1.0f;  // world units per texel
    float d0 = 0.0f;  // depth is measured from here, so that every caster's is positive
    int size = 0;
    // Depth along `travel` (+infinity where nothing casts), in bands of
    // band_rows rows (the last may have fewer): a band no edit reached is
    // shared with the maps before.
    static constexpr int band_rows = 256;
    std::vector<std::shared_ptr<const face_grid>> bands;
    std::vector<const face_grid*> band_view;  // the same, for lookups
    float at(int x, int y) const {
      return band_view[std::size_t(y / band_rows)]
          ->depth[std::size_t(y % band_rows) * std::size_t(size) + std::size_t(x)];
    }
  };
  const cube& cube_of(std::size_t light) const { return *cubes_[light]; }
  const sun_map& sun() const { return sun_ ? *sun_ : no_sun_; }
  // Whether light `light`'s cube (or, for light_count(), the sun's map) is
  // the one of the maps this build started from (see build).
  bool kept_from_before(std::size_t light) const {
    return light < cubes_.size() ? reused_light_[light] != no_light : reused_sun_;
  }

  // What the maps were built from, for matches().
  struct model_key {
    std::shared_ptr<const mesh> geometry;  // held, so that no other mesh takes its address
    glm::vec3 position, rotation, scale;
    pivot_mode pivot;
    bool casts;
    aabb bounds;  // in the world, from the others
    bool operator==(const model_key& o) const {
      return geometry == o.geometry && position == o.position && rotation == o.rotation && scale == o.scale &&
             pivot == o.pivot && casts == o.casts;
    }
  };

 private:
  static constexpr std::size_t no_coverage = ~std::size_t(0);
  static constexpr std::size_t no_light = ~std::size_t(0);
  static const sun_map no_sun_;
  void classify(const scene& s, bool parallel, const shadow_maps* before, const std::vector<aabb>& changed);

  std::vector<std::shared_ptr<const cube>> cubes_;
  std::shared_ptr<const sun_map> sun_;  // null: no sun lights the scene
  // Per light, the index in `before` of the cube shared with it, or no_light;
  // whether the sun's map was shared.
  std::vector<std::size_t> reused_light_;
  bool reused_sun_ = false;
  // Per light, the index in `before` of the cube it was shared with or copied
  // from, or no_light; whether the sun's map was copied from `before`'s.
  std::vector<std::size_t> from_light_;
  bool sun_from_before_ = false;
  std::vector<std::size_t> key_coverage_;
  std::chrono::steady_clock::time_point
      source_made_{};                        // per models_ entry: its start in coverage_, or no_coverage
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
  // When these maps (exact or not) are the first to show snapshots of a
  // lineage, those made up to the one they were built from (see
  // shadow_lineage::unshown): how long after each was made, in ms, the
  // oldest first; at most eight, the rest counted in `shown` only.
  static constexpr int shown_kept = 8;
  double shown_ms[shown_kept] = {};
  int shown = 0;
};
maps_for_frame shadow_maps_of(const scene& s, bool parallel);

// Starts building the maps of `s`, a new snapshot of a lineage whose latest
// maps are another's, in the background now rather than at its first frame
// (an edit calls it, so that the frames after it wait the least for its
// shadows). Does nothing for a scene without shadows or without a lineage.
void start_shadow_maps(const scene& s);

}  // namespace roomcast::render
