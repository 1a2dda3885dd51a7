#include "level/level_reader.hpp"

#include <algorithm>
#include <cmath>
#include <exception>
#include <initializer_list>
#include <set>
#include <utility>

#include <boost/json.hpp>

#include "level/exact_json.hpp"
#include "level/names.hpp"

namespace roomcast::level {

namespace json = boost::json;
namespace fs = std::filesystem;

namespace {

// ---------------------------------------------------------------------------
// Validation
// ---------------------------------------------------------------------------

// The rule a number must obey, and the words that say so.
struct number_rule {
  bool (*ok)(double);
  const char* text;
};

const number_rule coordinate_rule{[](double x) { return std::isfinite(x) && std::abs(x) <= 1e6; },
                                  "must be a finite number within -1e6..1e6"};
const number_rule scale_rule{[](double x) { return std::isfinite(x) && x != 0 && std::abs(x) <= 1e4; },
                             "must be a non-zero finite number within -1e4..1e4"};
const number_rule power_rule{[](double x) { return std::isfinite(x) && x >= 0 && x <= 1e13; },
                             "must be a finite number >= 0 and <= 1e13"};
const number_rule speed_rule{[](double x) { return x >= 0 && x <= 1000; }, "must be in 0..1000"};
const number_rule size_rule{[](double x) { return x > 0 && x <= 1e4; }, "must be > 0 and <= 1e4"};
const number_rule ambient_rule{[](double x) { return x >= 0 && x <= 1; }, "must be in 0..1"};
const number_rule fov_rule{[](double x) { return x >= 20 && x <= 120; }, "must be in 20..120"};
const number_rule pitch_rule{[](double x) { return x >= -89 && x <= 89; }, "must be in -89..89"};

constexpr std::size_t max_listed_warnings = 100;

// Collects the first error and the warnings of one parse, each starting with
// the file name and the field path.
class checker {
 public:
  explicit checker(std::string_view file_name)
      : prefix_(file_name.empty() ? std::string() : std::string(file_name) + ": ") {}

  // Records the error (the first one wins) and returns false, so a reader can
  // `return c.fail(...)`.
  bool fail(const std::string& path, std::string_view rule) {
    if (!error_) error_ = prefix_ + (path.empty() ? std::string() : path + ": ") + std::string(rule);
    return false;
  }

  void warn_unknown_fields(const json::object& o, const std::string& path,
                           std::initializer_list<std::string_view> known) {
    for (const auto& entry : o) {
      const std::string_view key(entry.key().data(), entry.key().size());
      if (std::find(known.begin(), known.end(), key) != known.end()) continue;
      if (warnings_.size() < max_listed_warnings) {
        warnings_.push_back(prefix_ + (path.empty() ? std::string(key) : path + "." + std::string(key)) +
                            ": unknown field, ignored");
      } else {
        ++unlisted_;
      }
    }
  }

  std::string error() const { return error_ ? *error_ : prefix_ + "invalid level"; }

  std::vector<std::string> take_warnings() {
    if (unlisted_ > 0) {
      warnings_.push_back(prefix_ + std::to_string(unlisted_) + " more unknown fields, ignored");
    }
    return std::move(warnings_);
  }

 private:
  std::string prefix_;
  std::optional<std::string> error_;
  std::vector<std::string> warnings_;
  std::size_t unlisted_ = 0;
};

std::string sub(const std::string& path, std::string_view key) {
  return path.empty() ? std::string(key) : path + "." + std::string(key);
}

std::string element(std::string_view array, std::size_t i) {
  return std::string(array) + "[" + std::to_string(i) + "]";
}

// A present, non-null field, or nullptr.
const json::value* field(const json::object& o, std::string_view key) {
  const json::value* v = o.if_contains(key);
  return v && !v->is_null() ? v : nullptr;
}

// Each value reader below reads one JSON value at `path` into `out`, or
// records why it cannot (the checker's fail) and returns false.

bool read_any_number(checker& c, const json::value& v, const std::string& path, double& out) {
  if (const double* d = v.if_double()) {
    out = *d;
  } else if (const std::int64_t* i = v.if_int64()) {
    out = static_cast<double>(*i);
  } else if (const std::uint64_t* u = v.if_uint64()) {
    out = static_cast<double>(*u);
  } else {
    return c.fail(path, "expected a number");
  }
  return true;
}

bool read_number(checker& c, const json::value& v, const std::string& path, const number_rule& rule,
                 double& out) {
  double d = 0;
  if (!read_any_number(c, v, path, d)) return false;
  if (!rule.ok(d)) return c.fail(path, rule.text);
  out = d;
  return true;
}

template <std::size_t N>
bool read_components(checker& c, const json::array& a, const std::string& path, const number_rule& rule,
                     std::array<double, N>& out) {
  std::array<double, N> v{};
  for (std::size_t i = 0; i < N; ++i) {
    if (!read_number(c, a[i], element(path, i), rule, v[i])) return false;
  }
  out = v;
  return true;
}

bool read_vec3(checker& c, const json::value& v, const std::string& path, const number_rule& rule,
               vec3& out) {
  const json::array* a = v.if_array();
  if (!a || a->size() != 3) return c.fail(path, "expected [x,y,z]");
  return read_components(c, *a, path, rule, out);
}

bool read_scale(checker& c, const json::value& v, const std::string& path, vec3& out) {
  if (v.is_number()) {
    double s = 0;
    if (!read_number(c, v, path, scale_rule, s)) return false;
    out = {s, s, s};
    return true;
  }
  const json::array* a = v.if_array();
  if (!a || a->size() != 3) return c.fail(path, "expected a number or [x,y,z]");
  return read_components(c, *a, path, scale_rule, out);
}

bool read_size(checker& c, const json::value& v, const std::string& path, std::array<double, 2>& out) {
  const json::array* a = v.if_array();
  if (!a || a->size() != 2) return c.fail(path, "expected [w,h]");
  return read_components(c, *a, path, size_rule, out);
}

// A sprite's target: present means walking toward it.
bool read_target(checker& c, const json::value& v, const std::string& path, std::optional<vec3>& out) {
  vec3 target{};
  if (!read_vec3(c, v, path, coordinate_rule, target)) return false;
  out = target;
  return true;
}

bool read_direction(checker& c, const json::value& v, const std::string& path, vec3& out) {
  if (!read_vec3(c, v, path, coordinate_rule, out)) return false;
  if (out == vec3{0, 0, 0}) return c.fail(path, "must not be [0,0,0]");
  return true;
}

bool read_color(checker& c, const json::value& v, const std::string& path, rgb& out) {
  const json::string* s = v.if_string();
  std::optional<rgb> color;
  if (s) color = parse_hex_color(std::string_view(s->data(), s->size()));
  if (!color) return c.fail(path, "expected \"#rrggbb\"");
  out = *color;
  return true;
}

bool read_bool(checker& c, const json::value& v, const std::string& path, bool& out) {
  const bool* b = v.if_bool();
  if (!b) return c.fail(path, "expected true or false");
  out = *b;
  return true;
}

// A name a person gave an object: at most max_object_name_bytes; empty is none.
bool read_object_name(checker& c, const json::value& v, const std::string& path, std::string& out) {
  const json::string* s = v.if_string();
  if (!s) return c.fail(path, "expected a string");
  if (s->size() > max_object_name_bytes)
    return c.fail(path, "at most " + std::to_string(max_object_name_bytes) + " bytes");
  out.assign(s->data(), s->size());
  return true;
}

bool read_level_name(checker& c, const json::value& v, const std::string& path, std::string& out) {
  const json::string* s = v.if_string();
  if (!s) return c.fail(path, "expected a string");
  out.assign(s->data(), s->size());
  return true;
}

bool read_id(checker& c, const json::value& v, const std::string& path, std::string& out) {
  const json::string* s = v.if_string();
  if (!s || s->empty()) return c.fail(path, "expected a non-empty string");
  out.assign(s->data(), s->size());
  return true;
}

bool read_path(checker& c, const json::value& v, const std::string& path, std::string& out) {
  const json::string* s = v.if_string();
  if (!s || s->empty()) return c.fail(path, "expected a non-empty path string");
  out.assign(s->data(), s->size());
  return true;
}

// A path to an image asset: what asset_kind_of calls a texture.
bool read_image_path(checker& c, const json::value& v, const std::string& path, std::string& out) {
  const json::string* s = v.if_string();
  if (!s || asset_kind_of(std::string_view(s->data(), s->size())) != asset_kind::texture)
    return c.fail(path, "expected a path to a .png, .jpg or .jpeg image");
  out.assign(s->data(), s->size());
  return true;
}

bool read_pivot(checker& c, const json::value& v, const std::string& path, std::string& out) {
  const json::string* s = v.if_string();
  if (!s || (*s != "base" && *s != "center" && *s != "origin"))
    return c.fail(path, "expected \"base\", \"center\" or \"origin\"");
  out.assign(s->data(), s->size());
  return true;
}

// The fields of one object at `path`, read by key with the value readers
// above. Each returns false once an error is recorded, so that the fields of
// an object are read in a chain of && and the first error stops it.
class object_fields {
 public:
  object_fields(checker& c, const json::object& o, std::string path) : c_(c), o_(o), path_(std::move(path)) {}

  // A field that may be absent (or null): then `out` keeps its default.
  template <class Read, class... Args>
  bool optional(std::string_view key, Read read, Args&&... args) const {
    const json::value* v = field(o_, key);
    return !v || read(c_, *v, sub(path_, key), std::forward<Args>(args)...);
  }

  // A field that must be there; `what` says what is expected.
  template <class Read, class... Args>
  bool required(std::string_view key, std::string_view what, Read read, Args&&... args) const {
    const json::value* v = field(o_, key);
    if (!v) return c_.fail(sub(path_, key), "missing; expected " + std::string(what));
    return read(c_, *v, sub(path_, key), std::forward<Args>(args)...);
  }

 private:
  checker& c_;
  const json::object& o_;
  std::string path_;
};

const json::object* read_object(checker& c, const json::value& v, const std::string& path) {
  const json::object* o = v.if_object();
  if (!o) c.fail(path, "expected an object");
  return o;
}

const json::array* read_list(checker& c, const json::value& v, const std::string& path, std::size_t limit,
                             std::string_view what) {
  const json::array* a = v.if_array();
  if (!a) {
    c.fail(path, "expected an array");
    return nullptr;
  }
  if (a->size() > limit) {
    c.fail(path, "a level holds at most " + std::to_string(limit) + " " + std::string(what) +
                     ", this one has " + std::to_string(a->size()));
    return nullptr;
  }
  return a;
}

bool read_model(checker& c, const json::object& o, const std::string& path, model_doc& m) {
  c.warn_unknown_fields(o, path,
                        {"id", "name", "group", "frozen", "asset", "position", "rotation", "scale", "color",
                         "pivot", "backface_cull", "collide", "cast_shadows", "texture"});
  const object_fields f(c, o, path);
  return f.optional("id", read_id, m.id) && f.optional("name", read_object_name, m.name) &&
         f.optional("group", read_object_name, m.group) && f.optional("frozen", read_bool, m.frozen) &&
         f.required("asset", "a non-empty path string", read_path, m.asset) &&
         f.optional("position", read_vec3, coordinate_rule, m.position) &&
         f.optional("rotation", read_vec3, coordinate_rule, m.rotation) &&
         f.optional("scale", read_scale, m.scale) && f.optional("color", read_color, m.color) &&
         f.optional("pivot", read_pivot, m.pivot) &&
         f.optional("backface_cull", read_bool, m.backface_cull) &&
         f.optional("collide", read_bool, m.collide) &&
         f.optional("cast_shadows", read_bool, m.cast_shadows) &&
         f.optional("texture", read_image_path, m.texture);
}

bool read_sprite(checker& c, const json::object& o, const std::string& path, sprite_doc& s) {
  c.warn_unknown_fields(o, path,
                        {"id", "name", "group", "frozen", "texture", "position", "size", "target", "speed",
                         "loop", "billboard", "yaw"});
  const object_fields f(c, o, path);
  return f.optional("id", read_id, s.id) && f.optional("name", read_object_name, s.name) &&
         f.optional("group", read_object_name, s.group) && f.optional("frozen", read_bool, s.frozen) &&
         f.required("texture", "a non-empty path string", read_path, s.texture) &&
         f.required("position", "[x,y,z]", read_vec3, coordinate_rule, s.position) &&
         f.optional("size", read_size, s.size) && f.optional("target", read_target, s.target) &&
         f.optional("speed", read_number, speed_rule, s.speed) && f.optional("loop", read_bool, s.loop) &&
         f.optional("billboard", read_bool, s.billboard) &&
         f.optional("yaw", read_number, coordinate_rule, s.yaw);
}

bool read_light(checker& c, const json::object& o, const std::string& path, light_doc& l) {
  c.warn_unknown_fields(o, path, {"id", "name", "group", "frozen", "position", "power", "color"});
  const object_fields f(c, o, path);
  return f.optional("id", read_id, l.id) && f.optional("name", read_object_name, l.name) &&
         f.optional("group", read_object_name, l.group) && f.optional("frozen", read_bool, l.frozen) &&
         f.required("position", "[x,y,z]", read_vec3, coordinate_rule, l.position) &&
         f.optional("power", read_number, power_rule, l.power) && f.optional("color", read_color, l.color);
}

bool read_sun(checker& c, const json::object& o, const std::string& path, sun_doc& s) {
  c.warn_unknown_fields(o, path, {"direction", "power", "color"});
  const object_fields f(c, o, path);
  return f.optional("direction", read_direction, s.direction) &&
         f.optional("power", read_number, power_rule, s.power) && f.optional("color", read_color, s.color);
}

bool read_camera(checker& c, const json::object& o, const std::string& path, camera_doc& cam) {
  c.warn_unknown_fields(o, path, {"position", "yaw", "pitch"});
  const object_fields f(c, o, path);
  return f.optional("position", read_vec3, coordinate_rule, cam.position) &&
         f.optional("yaw", read_number, coordinate_rule, cam.yaw) &&
         f.optional("pitch", read_number, pitch_rule, cam.pitch);
}

bool read_sun_value(checker& c, const json::value& v, const std::string& path, std::optional<sun_doc>& out) {
  const json::object* o = read_object(c, v, path);
  sun_doc sun;
  if (!o || !read_sun(c, *o, path, sun)) return false;
  out = sun;
  return true;
}

bool read_spawn(checker& c, const json::value& v, const std::string& path, camera_doc& out) {
  const json::object* o = read_object(c, v, path);
  return o && read_camera(c, *o, path, out);
}

// Reads each element of the array `key` (if present) into `out` with `read`.
template <class Doc, class Reader>
bool read_elements(checker& c, const json::object& root, std::string_view key, std::size_t limit,
                   std::string_view what, std::vector<Doc>& out, Reader read) {
  const json::value* v = field(root, key);
  if (!v) return true;
  const json::array* a = read_list(c, *v, std::string(key), limit, what);
  if (!a) return false;
  out.reserve(a->size());
  for (std::size_t i = 0; i < a->size(); ++i) {
    const std::string path = element(key, i);
    const json::object* o = read_object(c, (*a)[i], path);
    if (!o) return false;
    Doc d;
    if (!read(c, *o, path, d)) return false;
    out.push_back(std::move(d));
  }
  return true;
}

// Ids are unique across models, sprites and lights (a selection is an id
// alone); missing ones get the kind's letter and the next unused number.
bool check_and_assign_ids(checker& c, level_doc& level) {
  std::set<std::string, std::less<>> used;
  auto check = [&](auto& docs, std::string_view key) {
    for (std::size_t i = 0; i < docs.size(); ++i) {
      const std::string& id = docs[i].id;
      if (id.empty()) continue;
      if (!used.insert(id).second) return c.fail(sub(element(key, i), "id"), "duplicate id \"" + id + "\"");
    }
    return true;
  };
  if (!check(level.models, "models") || !check(level.sprites, "sprites") || !check(level.lights, "lights"))
    return false;
  auto assign = [&](auto& docs, char letter) {
    std::size_t n = 1;
    for (auto& d : docs) {
      if (!d.id.empty()) continue;
      while (used.count(letter + std::to_string(n))) ++n;
      d.id = letter + std::to_string(n);
      used.insert(d.id);
      ++n;
    }
  };
  assign(level.models, 'm');
  assign(level.sprites, 's');
  assign(level.lights, 'l');
  return true;
}

// The level's own fields (set_level changes them): name, ambient, spawn,
// fov, background, shadows.
bool read_settings(checker& c, const json::object& o, level_doc& level) {
  const object_fields f(c, o, "");
  return f.optional("name", read_level_name, level.name) &&
         f.optional("ambient", read_number, ambient_rule, level.ambient) &&
         f.optional("spawn", read_spawn, level.spawn) &&
         f.optional("fov", read_number, fov_rule, level.fov) &&
         f.optional("background", read_color, level.background) &&
         f.optional("shadows", read_bool, level.shadows);
}

bool read_level(checker& c, const json::value& root_value, level_doc& level) {
  const json::object* root = root_value.if_object();
  if (!root) return c.fail("", "expected a JSON object (a level file or a scene object)");
  c.warn_unknown_fields(*root, "",
                        {"format", "version", "name", "models", "sprites", "lights", "sun", "ambient",
                         "spawn", "fov", "background", "shadows"});

  const json::value* format = field(*root, "format");
  if (format) {
    const json::string* s = format->if_string();
    if (!s || *s != "roomcast-level") return c.fail("format", "expected \"roomcast-level\"");
  }
  if (const json::value* version = field(*root, "version")) {
    double v = 0;
    if (!version->is_number() || !read_any_number(c, *version, "version", v) || v != 1)
      return c.fail("version", "unsupported; this server reads version 1");
  } else if (format) {
    return c.fail("version", "missing; expected 1");
  }
  if (!read_elements(c, *root, "models", max_models, "models", level.models, read_model)) return false;
  if (!read_elements(c, *root, "sprites", max_sprites, "sprites", level.sprites, read_sprite)) return false;
  if (!read_elements(c, *root, "lights", max_lights, "lights", level.lights, read_light)) return false;
  const object_fields f(c, *root, "");
  return f.optional("sun", read_sun_value, level.sun) && read_settings(c, *root, level) &&
         check_and_assign_ids(c, level);
}

}  // namespace

result<parsed_level> parse_level(std::string_view json_text, std::string_view file_name) {
  const std::string prefix = file_name.empty() ? std::string("line ") : std::string(file_name) + ":";
  json::error_code ec;
  std::size_t offset = 0;
  std::optional<json::value> root;
  try {
    root = parse_json_exact(json_text, ec, offset);
  } catch (const std::exception& e) {  // out of memory: the document is too large for us
    return error{prefix + "1: cannot parse JSON: " + e.what()};
  }
  if (!root) {
    offset = std::min(offset, json_text.size());
    const auto line = 1 + std::count(json_text.begin(), json_text.begin() + offset, '\n');
    return error{prefix + std::to_string(line) + ": invalid JSON: " + ec.message()};
  }
  checker c(file_name);
  parsed_level parsed;
  if (!read_level(c, *root, parsed.level)) return error{c.error()};
  parsed.warnings = c.take_warnings();
  return parsed;
}

namespace {

// Runs one of the element readers on a bare object: paths start at its fields.
template <class Doc, class Reader>
result<Doc> read_one(const json::object& o, Reader read) {
  checker c("");
  Doc d;
  if (!read(c, o, std::string(), d)) return error{c.error()};
  return d;
}

}  // namespace

result<model_doc> read_model_object(const json::object& o) {
  return read_one<model_doc>(o, read_model);
}
result<sprite_doc> read_sprite_object(const json::object& o) {
  return read_one<sprite_doc>(o, read_sprite);
}
result<light_doc> read_light_object(const json::object& o) {
  return read_one<light_doc>(o, read_light);
}
result<sun_doc> read_sun_object(const json::object& o) {
  return read_one<sun_doc>(o, read_sun);
}
result<level_doc> read_level_settings(const json::object& o, level_doc base) {
  checker c("");
  if (!read_settings(c, o, base)) return error{c.error()};
  return base;
}
result<double> read_ambient_value(const json::value& v) {
  checker c("");
  double ambient = 0;
  if (!read_number(c, v, "ambient", ambient_rule, ambient)) return error{c.error()};
  return ambient;
}

}  // namespace roomcast::level
