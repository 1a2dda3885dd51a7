#pragma once

#include <cstdint>
#include <memory>
#include <vector>

#include "renderer/image.hpp"
#include "renderer/scene.hpp"
#include "renderer/shadow_maps.hpp"

namespace roomcast::render {

// What one frame cost and drew.
struct frame_stats {
  std::uint64_t triangles_submitted = 0;  // every triangle of every model, culled or not
  std::uint64_t triangles_drawn = 0;      // after culling and clipping, reaching the tiles
  std::uint32_t models_culled = 0;        // whole models outside the view frustum
  double ms = 0.0;                        // the whole frame
  double vertex_ms = 0.0;                 // culling, vertex transform and lighting
  double setup_ms = 0.0;                  // clipping, triangle setup, binning (and sprites)
  double raster_ms = 0.0;                 // tiles: clearing, rasterizing, copying out
  double shadow_build_ms = 0.0;           // building the scene's shadow maps (0: reused)
  double shade_ms = 0.0;                  // a shadowed frame's shading pass
  // When this frame is the first to show edits' shadows: how long after
  // each edit's snapshot was made (maps_for_frame::shown).
  double shadows_shown_ms[maps_for_frame::shown_kept] = {};
  int shadows_shown = 0;  // how many; the ms of the first shown_kept
};

// Where a frame goes: the colour image (RGBA, alpha 255) and, if wanted, an
// id per pixel (the model's or sprite's `id`, 0 for background) for picking.
struct frame_target {
  image* color = nullptr;
  std::vector<std::uint32_t>* ids = nullptr;
};

// How a context draws its frames. No option changes a pixel by more than rounding.
struct render_options {
  // The coarse depth test per 8x8 block (docs/renderer.md "Coarse depth"):
  // skips blocks a triangle cannot reach. Off only to measure what it saves.
  bool coarse_depth = true;
  // In a shadowed frame (docs/renderer.md "Shadows"): triangles the maps are
  // sure of drawn without the shading pass, and the pass eight pixels at a
  // time. Off, every receiving pixel looks up every light that reaches it,
  // whatever the maps' classification says: only to compare.
  bool shadow_shortcuts = true;
};

// The reusable working memory of one frame pipeline: vertex and bin buffers,
// the depth buffer. It grows to the largest frame seen and is then reused, so
// frames do not allocate. One context renders one frame at a time; several
// contexts render concurrently (they share nothing).
class render_context {
 public:
  // threads: how many threads a frame may use (0 or 1: the calling thread only).
  explicit render_context(int threads = 0, render_options options = {});
  ~render_context();
  render_context(const render_context&) = delete;
  render_context& operator=(const render_context&) = delete;

  int threads() const;
  const render_options& options() const;

  struct impl;
  impl& get() { return *impl_; }

 private:
  std::unique_ptr<impl> impl_;
};

// Renders `s` seen from `cam` into `target` (whose colour image sets the size)
// following docs/rendering.md exactly.
frame_stats render_frame(const scene& s, const camera& cam, frame_target target, render_context& ctx);

}  // namespace roomcast::render
