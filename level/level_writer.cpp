#include "level/level_writer.hpp"

#include <charconv>
#include <cmath>
#include <utility>

#include <boost/json.hpp>

namespace roomcast::level {

namespace json = boost::json;
namespace fs = std::filesystem;

namespace {

// ---------------------------------------------------------------------------
// JSON text out
// ---------------------------------------------------------------------------

// Integral values as integers (exact below 2^53), so files say 60, not 6E1;
// JSON has no infinity, so a non-finite value (never in a valid level) is null.
json::value number(double d) {
  if (!std::isfinite(d)) return nullptr;
  if (std::trunc(d) == d && std::abs(d) < 9007199254740992.0) return static_cast<std::int64_t>(d);
  return d;
}

json::array number_array(const double* v, std::size_t n) {
  json::array a;
  a.reserve(n);
  for (std::size_t i = 0; i < n; ++i) a.push_back(number(v[i]));
  return a;
}

json::array vec_json(const vec3& v) {
  return number_array(v.data(), v.size());
}

void append_number(std::string& out, double d) {
  if (!std::isfinite(d)) {
    out += "null";
    return;
  }
  if (d == 0) d = 0;  // no "-0"
  char buf[32];
  // Shortest text that converts back to the same double.
  auto r = std::to_chars(buf, buf + sizeof buf, d);
  out.append(buf, r.ptr);
}

void append_string(std::string& out, json::string_view s) {
  out += json::serialize(s);
}

// The elements of `range` between `open` and `close`, ", " between them.
template <class Range, class Append>
void append_joined(std::string& out, char open, char close, const Range& range, Append append) {
  out += open;
  bool first = true;
  for (const auto& e : range) {
    if (!first) out += ", ";
    first = false;
    append(e);
  }
  out += close;
}

// One value on one line, with a space after each comma and colon. Numbers
// that are not integers in their shortest round-trip form; null, booleans,
// integers and strings as Boost.JSON writes them.
void append_inline(std::string& out, const json::value& v) {
  if (const json::array* a = v.if_array()) {
    append_joined(out, '[', ']', *a, [&](const json::value& e) { append_inline(out, e); });
  } else if (const json::object* o = v.if_object()) {
    append_joined(out, '{', '}', *o, [&](const json::key_value_pair& e) {
      append_string(out, e.key());
      out += ": ";
      append_inline(out, e.value());
    });
  } else if (const double* d = v.if_double()) {
    append_number(out, *d);
  } else {
    out += json::serialize(v);
  }
}

// The shape every object writer shares: the id first, when there is one (a
// document not yet parsed may have none: parse_level assigns it).
// The name a person gave the object, its group and frozen follow, each only
// when set, so that files written before them keep their bytes.
template <class Doc>
json::object with_id(const Doc& d) {
  json::object o;
  if (!d.id.empty()) o["id"] = d.id;
  if (!d.name.empty()) o["name"] = d.name;
  if (!d.group.empty()) o["group"] = d.group;
  if (d.frozen) o["frozen"] = true;
  return o;
}

}  // namespace

json::object model_to_json(const model_doc& m) {
  json::object o = with_id(m);
  o["asset"] = m.asset;
  o["position"] = vec_json(m.position);
  o["rotation"] = vec_json(m.rotation);
  o["scale"] = vec_json(m.scale);
  o["color"] = to_hex(m.color);
  o["pivot"] = m.pivot;
  o["backface_cull"] = m.backface_cull;
  o["collide"] = m.collide;
  // Written only when off, so that levels from before shadows read and
  // write back the same.
  if (!m.cast_shadows) o["cast_shadows"] = false;
  if (!m.texture.empty()) o["texture"] = m.texture;
  return o;
}

std::vector<std::pair<std::string_view, json::value>> omitted_defaults(std::string_view noun) {
  std::vector<std::pair<std::string_view, json::value>> out{{"name", ""}, {"group", ""}, {"frozen", false}};
  if (noun == "model") {
    out.emplace_back("cast_shadows", true);
    out.emplace_back("texture", nullptr);
  }
  return out;
}

json::object sprite_to_json(const sprite_doc& s) {
  json::object o = with_id(s);
  o["texture"] = s.texture;
  o["position"] = vec_json(s.position);
  o["size"] = number_array(s.size.data(), s.size.size());
  o["target"] = s.target ? json::value(vec_json(*s.target)) : json::value(nullptr);
  o["speed"] = number(s.speed);
  o["loop"] = s.loop;
  o["billboard"] = s.billboard;
  o["yaw"] = number(s.yaw);
  return o;
}

json::object light_to_json(const light_doc& l) {
  json::object o = with_id(l);
  o["position"] = vec_json(l.position);
  o["power"] = number(l.power);
  o["color"] = to_hex(l.color);
  return o;
}

json::object sun_to_json(const sun_doc& s) {
  json::object o;
  o["direction"] = vec_json(s.direction);
  o["power"] = number(s.power);
  o["color"] = to_hex(s.color);
  return o;
}

json::value ambient_to_json(double ambient) {
  return number(ambient);
}

namespace {

// A list of objects, each written by `write`.
template <class Doc>
json::array list_json(const std::vector<Doc>& docs, json::object (*write)(const Doc&)) {
  json::array a;
  a.reserve(docs.size());
  for (const Doc& d : docs) a.push_back(write(d));
  return a;
}

}  // namespace

json::object level_settings_to_json(const level_doc& level) {
  const json::object scene = scene_to_json(level);
  json::object o;
  o["name"] = level.name;
  for (std::string_view key : {"ambient", "spawn", "fov", "background"}) o[key] = scene.at(key);
  o["shadows"] = level.shadows;
  return o;
}

json::object scene_to_json(const level_doc& level) {
  json::object scene;
  scene["models"] = list_json(level.models, model_to_json);
  scene["sprites"] = list_json(level.sprites, sprite_to_json);
  scene["lights"] = list_json(level.lights, light_to_json);
  if (level.sun) scene["sun"] = sun_to_json(*level.sun);
  scene["ambient"] = ambient_to_json(level.ambient);
  json::object spawn;
  spawn["position"] = vec_json(level.spawn.position);
  spawn["yaw"] = number(level.spawn.yaw);
  spawn["pitch"] = number(level.spawn.pitch);
  scene["spawn"] = std::move(spawn);
  scene["fov"] = number(level.fov);
  scene["background"] = to_hex(level.background);
  // Written only when on, so levels without shadows keep their bytes.
  if (level.shadows) scene["shadows"] = true;
  return scene;
}

std::string serialize_level(const level_doc& level) {
  const json::object scene = scene_to_json(level);
  const json::value format("roomcast-level");
  const json::value version(1);
  const json::value name(level.name);
  std::vector<std::pair<std::string_view, const json::value*>> entries{
      {"format", &format}, {"version", &version}, {"name", &name}};
  for (std::string_view key :
       {"fov", "background", "ambient", "shadows", "spawn", "sun", "lights", "models", "sprites"}) {
    if (const json::value* v = scene.if_contains(key)) entries.emplace_back(key, v);
  }
  std::string out = "{\n";
  for (std::size_t i = 0; i < entries.size(); ++i) {
    const auto& [key, value] = entries[i];
    out += "  ";
    append_string(out, key);
    out += ": ";
    const json::array* list = value->if_array();
    if (list && !list->empty() && list->front().is_object()) {
      // One object per line: an edit to one model is a one-line diff.
      out += "[\n";
      for (std::size_t j = 0; j < list->size(); ++j) {
        out += "    ";
        append_inline(out, (*list)[j]);
        out += j + 1 < list->size() ? ",\n" : "\n";
      }
      out += "  ]";
    } else {
      append_inline(out, *value);
    }
    out += i + 1 < entries.size() ? ",\n" : "\n";
  }
  out += "}\n";
  return out;
}

}  // namespace roomcast::level
