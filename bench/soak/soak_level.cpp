#include "bench/soak/soak_level.hpp"

#include <algorithm>

#include "bench/support/bench_support.hpp"

namespace roomcast::bench::soak {

namespace json = boost::json;

level_box box_of(const json::object& scene) {
  bool any = false;
  level_box b{1e9, -1e9, 1e9, -1e9};
  auto take = [&](const json::value* pos) {
    const auto p = json_vec3(pos);
    if (!p) return;
    any = true;
    b.x0 = std::min(b.x0, (*p)[0]);
    b.x1 = std::max(b.x1, (*p)[0]);
    b.z0 = std::min(b.z0, (*p)[2]);
    b.z1 = std::max(b.z1, (*p)[2]);
  };
  for (const char* list : {"models", "lights", "sprites"})
    if (const auto* items = scene.if_contains(list); items && items->is_array())
      for (const auto& item : items->as_array()) {
        if (!item.is_object()) continue;
        const auto& o = item.as_object();
        if (json_string(o, "pivot") == "origin") continue;
        take(o.if_contains("position"));
      }
  if (const auto* sp = scene.if_contains("spawn"); sp && sp->is_object())
    take(sp->as_object().if_contains("position"));
  if (!any) return level_box{};
  // Not quite to the walls; a box too small to walk in gets some room.
  constexpr double margin = 0.5, least = 4;
  b.x0 += margin, b.x1 -= margin, b.z0 += margin, b.z1 -= margin;
  if (b.x1 - b.x0 < least) b.x0 = (b.x0 + b.x1 - least) / 2, b.x1 = b.x0 + least;
  if (b.z1 - b.z0 < least) b.z0 = (b.z0 + b.z1 - least) / 2, b.z1 = b.z0 + least;
  return b;
}

level_assets assets_of(const json::object& scene) {
  level_assets a;
  auto collect = [&](const char* list, const char* field, std::vector<std::string>& out, bool skip_shell) {
    const auto* items = scene.if_contains(list);
    if (!items || !items->is_array()) return;
    for (const auto& item : items->as_array()) {
      if (!item.is_object()) continue;
      if (skip_shell && json_string(item.as_object(), "pivot") == "origin") continue;
      const std::string path = json_string(item.as_object(), field);
      if (!path.empty() && std::find(out.begin(), out.end(), path) == out.end()) out.push_back(path);
    }
  };
  collect("models", "asset", a.models, true);
  collect("sprites", "texture", a.textures, false);
  return a;
}

}  // namespace roomcast::bench::soak
