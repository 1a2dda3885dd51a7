#pragma once

// A client's model of the scene for tests: the welcome's scene, then every
// applied op in order, as docs/protocol.md describes them; and random valid edits.

#include <algorithm>
#include <cstdint>
#include <random>
#include <string>

#include <boost/json.hpp>

#include "tests/e2e/peer.hpp"

namespace roomcast::test {

// The scene a client holds: welcome's, then every applied op in order.
inline void apply(json::object& scene, const json::object& op) {
  const std::string name = text(op, "op");
  json::object fields = op;
  fields.erase("op");
  if (name == "load_level") {
    scene = op.at("scene").as_object();
    return;
  }
  if (name == "set_ambient") {
    scene["ambient"] = op.at("ambient");
    return;
  }
  if (name == "set_sun") {
    if (op.contains("remove"))
      scene.erase("sun");
    else
      scene["sun"] = fields;
    return;
  }
  if (name == "set_level") {
    // The scene object holds the level's fields but its name, and shadows
    // only when on.
    for (const auto& f : fields)
      if (f.key() != "name") scene[f.key()] = f.value();
    if (!fields.at("shadows").as_bool()) scene.erase("shadows");
    return;
  }
  if (name == "save_level") return;
  if (name == "group") {
    // Every object named takes the group; the scene object writes a group
    // only when there is one.
    for (const char* list : {"models", "lights", "sprites"}) {
      for (json::value& item : scene[list].as_array()) {
        const auto& ids = op.at("ids").as_array();
        if (std::find(ids.begin(), ids.end(), item.at("id")) == ids.end()) continue;
        if (text(op, "group").empty())
          item.as_object().erase("group");
        else
          item.as_object()["group"] = op.at("group");
      }
    }
    return;
  }
  if (name == "batch") {
    for (const json::value& member : op.at("ops").as_array()) apply(scene, member.as_object());
    return;
  }
  const std::size_t us = name.find('_');
  const std::string verb = name.substr(0, us), list = name.substr(us + 1) + "s";
  json::array& items = scene[list].as_array();
  const auto at = std::find_if(items.begin(), items.end(),
                               [&](const json::value& v) { return v.at("id") == op.at("id"); });
  if (verb == "remove") {
    if (at != items.end()) items.erase(at);
  } else if (verb == "update") {
    // An update says a name, a group and frozen even when off (so that its
    // undo sets them); the scene object writes them only when set.
    if (fields.contains("name") && text(fields, "name").empty()) fields.erase("name");
    if (fields.contains("group") && text(fields, "group").empty()) fields.erase("group");
    if (const json::value* f = fields.if_contains("frozen"); f && *f == json::value(false))
      fields.erase("frozen");
    if (at != items.end()) *at = fields;
  } else {
    std::size_t index = items.size();
    if (const json::value* i = op.if_contains("index"))
      index = std::min(items.size(), std::size_t(i->to_number<std::uint64_t>()));
    fields.erase("index");
    items.insert(items.begin() + std::ptrdiff_t(index), fields);
  }
}

// A random valid edit of `scene` (as this client last knew it: someone may
// have removed the object meanwhile, which the server answers not_found).
inline json::object random_edit(std::mt19937& rng, const json::object& scene) {
  const auto pick = [&](std::size_t k) { return std::size_t(rng() % k); };
  const auto num = [&](double lo, double hi) { return lo + (hi - lo) * double(rng() % 10000) / 10000.0; };
  const auto& models = scene.at("models").as_array();
  const auto& lights = scene.at("lights").as_array();
  switch (pick(8)) {
    case 0:
      if (models.size() > 20) return {{"op", "remove_model"}, {"id", models[pick(models.size())].at("id")}};
      return {{"op", "add_model"},
              {"asset", "cube.obj"},
              {"position", json::array{num(-3, 3), 0, num(-3, 0)}},
              {"scale", num(0.1, 1)}};
    case 1:
    case 2:
      if (models.empty()) break;
      return {{"op", "update_model"},
              {"id", models[pick(models.size())].at("id")},
              {"position", json::array{num(-3, 3), 0, num(-3, 0)}},
              {"rotation", json::array{0, num(0, 360), 0}}};
    case 3:
      if (models.size() < 2) break;
      return {{"op", "remove_model"}, {"id", models[pick(models.size())].at("id")}};
    case 4:
      // Keep the level small: lights come and go.
      if (lights.size() > 8) return {{"op", "remove_light"}, {"id", lights[pick(lights.size())].at("id")}};
      return {{"op", "add_light"},
              {"position", json::array{num(-3, 3), num(0.5, 3), num(-3, 3)}},
              {"power", num(1, 9)}};
    case 5:
      if (lights.empty()) break;
      return {{"op", "update_light"}, {"id", lights[pick(lights.size())].at("id")}, {"power", num(0, 20)}};
    case 6:
      return {
          {"op", "set_sun"}, {"direction", json::array{num(-1, 1), -1, num(-1, 1)}}, {"power", num(0, 1)}};
    default:
      break;
  }
  return {{"op", "set_ambient"}, {"ambient", num(0, 1)}};
}

}  // namespace roomcast::test
