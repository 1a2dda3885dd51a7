#include "level/restore_ops.hpp"

#include <algorithm>
#include <map>
#include <string>

#include "level/level_writer.hpp"

namespace roomcast::level {
namespace {

namespace json = boost::json;

// What an update of `noun` must say so that the object ends as `fields`
// describes it: the fields an object leaves out when they hold their default.
void fill_defaults(std::string_view noun, json::object& fields) {
  for (auto& [key, fallback] : omitted_defaults(noun))
    if (!fields.contains(key)) fields[key] = std::move(fallback);
}

json::object with_op(std::string op, json::object fields) {
  json::object out;
  out["op"] = std::move(op);
  for (auto& [k, v] : fields) out[k] = std::move(v);
  return out;
}

// The file an object shows, which an update cannot change.
std::string_view fixed_field(std::string_view noun) {
  if (noun == "model") return "asset";
  if (noun == "sprite") return "texture";
  return {};
}

struct list_ops {
  json::array removes, updates, adds;
};

// One list. An object is kept (updated in place) when `target` holds it
// with the same fixed field and after every kept one before it, so that the
// kept objects are in target's order once the rest are gone; every other
// object of `target` is added at its index, lowest first, which puts it
// exactly there.
template <class Doc, class Write>
void diff_list(std::string_view noun, const std::vector<Doc>& current, const std::vector<Doc>& target,
               Write write, list_ops& out) {
  std::map<std::string, std::size_t> at;
  for (std::size_t i = 0; i < current.size(); ++i) at[current[i].id] = i;
  const std::string_view fixed = fixed_field(noun);
  std::vector<bool> kept(current.size(), false), placed(target.size(), false);
  std::size_t last = 0;
  bool any = false;
  for (std::size_t t = 0; t < target.size(); ++t) {
    const auto it = at.find(target[t].id);
    if (it == at.end() || (any && it->second < last)) continue;
    const json::object was = write(current[it->second]);
    json::object now = write(target[t]);
    if (!fixed.empty() && was.if_contains(fixed) != nullptr && now.if_contains(fixed) != nullptr &&
        was.at(fixed) != now.at(fixed))
      continue;
    kept[it->second] = placed[t] = true;
    last = it->second;
    any = true;
    if (was == now) continue;
    fill_defaults(noun, now);
    out.updates.push_back(with_op("update_" + std::string(noun), std::move(now)));
  }
  for (std::size_t i = 0; i < current.size(); ++i)
    if (!kept[i])
      out.removes.push_back(json::object{{"op", "remove_" + std::string(noun)}, {"id", current[i].id}});
  for (std::size_t t = 0; t < target.size(); ++t) {
    if (placed[t]) continue;
    json::object add = with_op("add_" + std::string(noun), write(target[t]));
    add["index"] = std::uint64_t(t);
    out.adds.push_back(std::move(add));
  }
}

}  // namespace

json::array restore_ops(const level_doc& current, const level_doc& target) {
  list_ops ops;
  diff_list("model", current.models, target.models, model_to_json, ops);
  diff_list("sprite", current.sprites, target.sprites, sprite_to_json, ops);
  diff_list("light", current.lights, target.lights, light_to_json, ops);
  json::array out;
  for (json::array* part : {&ops.removes, &ops.updates, &ops.adds})
    for (json::value& v : *part) out.push_back(std::move(v));
  if (current.sun != target.sun) {
    if (target.sun)
      out.push_back(with_op("set_sun", sun_to_json(*target.sun)));
    else
      out.push_back(json::object{{"op", "set_sun"}, {"remove", true}});
  }
  json::object settings = level_settings_to_json(target);
  if (level_settings_to_json(current) != settings) out.push_back(with_op("set_level", std::move(settings)));
  return out;
}

}  // namespace roomcast::level
