#include "level/scene_update.hpp"

#include <algorithm>
#include <memory>
#include <mutex>
#include <utility>
#include <vector>

#include "renderer/shadow_maps.hpp"

namespace roomcast::level {
namespace {

// How many elements at the front and at the back of two lists are equal,
// without overlapping: an edit changes one place, so everything else matches.
template <class T>
std::pair<std::size_t, std::size_t> common_ends(const std::vector<T>& a, const std::vector<T>& b) {
  const std::size_t n = std::min(a.size(), b.size());
  std::size_t front = 0;
  while (front < n && a[front] == b[front]) ++front;
  std::size_t back = 0;
  while (back < n - front && a[a.size() - 1 - back] == b[b.size() - 1 - back]) ++back;
  return {front, back};
}

// The instances of `next` (new list) from those of `old` where the documents
// are unchanged, and from `fresh` (built for the changed middle) elsewhere.
template <class Doc, class Instance>
std::vector<Instance> splice(const std::vector<Doc>& before, const std::vector<Doc>& after,
                             const std::vector<Instance>& old, std::vector<Instance>& fresh,
                             std::size_t front, std::size_t back) {
  std::vector<Instance> out;
  out.reserve(after.size());
  for (std::size_t i = 0; i < front; ++i) out.push_back(old[i]);
  for (auto& inst : fresh) out.push_back(std::move(inst));
  for (std::size_t i = before.size() - back; i < before.size(); ++i) out.push_back(old[i]);
  return out;
}

// The new snapshot's frames draw with the maps last built for this line of
// snapshots while its own are built in the background (renderer/shadow_maps.hpp).
void carry_shadow_lineage(const render::scene& old, render::scene& next) {
  if (!old.shadow_data || !next.shadow_data) return;
  std::lock_guard lock(old.shadow_data->mutex);
  auto& lineage = old.shadow_data->lineage;
  if (!lineage) lineage = std::make_shared<render::shadow_lineage>();
  if (old.shadow_data->maps) {
    std::lock_guard line(lineage->mutex);
    if (!lineage->latest) lineage->latest = old.shadow_data->maps;
  }
  next.shadow_data->lineage = lineage;
  std::lock_guard line(lineage->mutex);
  lineage->unshown.push_back(next.shadow_data->made);
}

}  // namespace

result<built_scene> update_scene(const level_doc& before, const render::scene& old, const level_doc& next,
                                 asset_store& assets) {
  if (old.models.size() != before.models.size() || old.sprites.size() != before.sprites.size()) {
    auto built = build_scene(next, assets.root(), assets);
    if (built) {
      carry_shadow_lineage(old, built->scene);
      render::start_shadow_maps(built->scene);
    }
    return built;
  }
  const auto [mf, mb] = common_ends(before.models, next.models);
  const auto [sf, sb] = common_ends(before.sprites, next.sprites);
  level_doc changed = next;
  changed.models.assign(next.models.begin() + std::ptrdiff_t(mf), next.models.end() - std::ptrdiff_t(mb));
  changed.sprites.assign(next.sprites.begin() + std::ptrdiff_t(sf), next.sprites.end() - std::ptrdiff_t(sb));
  auto built = build_scene(changed, assets.root(), assets);
  if (!built) return built.err();
  render::scene& scene = built->scene;
  scene.models = splice(before.models, next.models, old.models, scene.models, mf, mb);
  scene.sprites = splice(before.sprites, next.sprites, old.sprites, scene.sprites, sf, sb);
  carry_shadow_lineage(old, scene);
  // Picking ids are positions in the lists (see build_scene).
  for (std::size_t i = 0; i < scene.models.size(); ++i) scene.models[i].id = std::uint32_t(i + 1);
  for (std::size_t i = 0; i < scene.sprites.size(); ++i)
    scene.sprites[i].id = sprite_id_bit | std::uint32_t(i + 1);
  render::start_shadow_maps(scene);
  return built;
}

}  // namespace roomcast::level
