#include "server/session/protocol.hpp"

#include <algorithm>
#include <cmath>
#include <iterator>
#include <limits>

#include <boost/json/parse.hpp>
#include <boost/json/value.hpp>

#include "server/stream/frame_formats.hpp"

namespace roomcast::server {
namespace {

namespace json = boost::json;

// The integer a JSON number holds, if it holds one exactly (1280 or 1280.0).
std::optional<std::int64_t> as_integer(const json::value& v) {
  if (v.is_int64()) return v.get_int64();
  if (v.is_uint64()) {
    const std::uint64_t u = v.get_uint64();
    if (u > std::uint64_t(std::numeric_limits<std::int64_t>::max())) return std::nullopt;
    return std::int64_t(u);
  }
  if (v.is_double()) {
    const double d = v.get_double();
    if (!std::isfinite(d) || std::floor(d) != d || std::fabs(d) > 9e15) return std::nullopt;
    return std::int64_t(d);
  }
  return std::nullopt;
}

// The frame formats' names as a rule says them: "\"jpeg\", \"png\" or \"h264\"".
std::string format_names() {
  std::string out;
  const auto formats = frame_formats();
  for (std::size_t i = 0; i < formats.size(); ++i) {
    if (i > 0) out += i + 1 == formats.size() ? " or " : ", ";
    out += "\"" + std::string(formats[i].name) + "\"";
  }
  return out;
}

std::optional<double> as_finite(const json::value& v) {
  if (!v.is_number()) return std::nullopt;
  const double d = v.to_number<double>();
  if (!std::isfinite(d)) return std::nullopt;
  return d;
}

// Reads the fields of one message, keeping the first error, which names the
// field as "<type>.<field>". A null field counts as absent.
class field_reader {
 public:
  field_reader(const json::object& obj, std::string_view type) : obj_(obj), type_(type) {}

  const json::object& object() const { return obj_; }
  bool failed() const { return failed_; }
  const std::string& error() const { return error_; }

  const json::value* find(std::string_view key) const {
    const json::value* v = obj_.if_contains(key);
    return v && !v->is_null() ? v : nullptr;
  }

  std::optional<std::int64_t> integer(std::string_view key, std::int64_t lo, std::int64_t hi, bool required) {
    const json::value* v = find(key);
    if (!v) return required ? fail(key, range_rule(lo, hi)) : std::nullopt;
    const auto i = as_integer(*v);
    if (!i || *i < lo || *i > hi) return fail(key, range_rule(lo, hi));
    return i;
  }

  std::optional<double> number(std::string_view key, double limit, bool required) {
    const std::string rule = "must be a finite number in -" + limit_text(limit) + ".." + limit_text(limit);
    const json::value* v = find(key);
    if (!v) return required ? fail(key, rule) : std::nullopt;
    const auto d = as_finite(*v);
    if (!d || std::fabs(*d) > limit) return fail(key, rule);
    return d;
  }

  std::optional<std::string> string(std::string_view key, std::size_t max_bytes, bool required,
                                    bool allow_empty) {
    const std::string rule = std::string("must be a ") + (allow_empty ? "" : "non-empty ") +
                             "string of at most " + std::to_string(max_bytes) + " bytes";
    const json::value* v = find(key);
    if (!v) return required ? fail(key, rule) : std::nullopt;
    if (!v->is_string()) return fail(key, rule);
    const json::string& s = v->get_string();
    if (s.size() > max_bytes || (!allow_empty && s.empty())) return fail(key, rule);
    return std::string(s);
  }

  std::optional<bool> boolean(std::string_view key, bool required) {
    const json::value* v = find(key);
    if (!v) return required ? fail(key, "must be true or false") : std::nullopt;
    if (!v->is_bool()) return fail(key, "must be true or false");
    return v->get_bool();
  }

  std::optional<level::vec3> vector3(std::string_view key, double limit, bool required) {
    const std::string rule =
        "must be [x,y,z] of finite numbers in -" + limit_text(limit) + ".." + limit_text(limit);
    const json::value* v = find(key);
    if (!v) return required ? fail(key, rule) : std::nullopt;
    if (!v->is_array() || v->get_array().size() != 3) return fail(key, rule);
    level::vec3 out{};
    for (std::size_t i = 0; i < 3; ++i) {
      const auto d = as_finite(v->get_array()[i]);
      if (!d || std::fabs(*d) > limit) return fail(key, rule);
      out[i] = *d;
    }
    return out;
  }

  std::nullopt_t fail(std::string_view key, std::string_view rule) {
    if (!failed_) {
      failed_ = true;
      error_ = std::string(type_) + "." + std::string(key) + ": " + std::string(rule);
    }
    return std::nullopt;
  }

 private:
  static std::string range_rule(std::int64_t lo, std::int64_t hi) {
    return "must be an integer in " + std::to_string(lo) + ".." + std::to_string(hi);
  }
  static std::string limit_text(double limit) {
    return limit >= 1e6 ? "1e" + std::to_string(int(std::lround(std::log10(limit))))
                        : std::to_string(std::int64_t(limit));
  }

  const json::object& obj_;
  std::string_view type_;
  bool failed_ = false;
  std::string error_;
};

std::optional<int> to_int(const std::optional<std::int64_t>& v) {
  return v ? std::optional<int>(int(*v)) : std::nullopt;
}

using parsed = std::variant<command, std::string>;  // the command, or the invalid_argument message

constexpr std::size_t max_formats = 8;
const std::string formats_rule = "must be an array of at most 8 strings (\"h264\", \"jpeg\", \"png\")";

parsed parse_hello(field_reader& r) {
  hello_cmd h;
  const json::value* protocol = r.find("protocol");
  const auto p = protocol ? as_integer(*protocol) : std::nullopt;
  if (!p || *p != 1) return std::string("hello.protocol: must be 1");
  h.session = r.string("session", max_id_bytes, true, false).value_or("");
  h.token = r.string("token", max_token_bytes, false, true).value_or("");
  h.name = r.string("name", max_name_bytes, false, true).value_or("");
  h.width = to_int(r.integer("width", min_view_width, max_view_width, false));
  h.height = to_int(r.integer("height", min_view_height, max_view_height, false));
  h.resume = r.string("resume", max_token_bytes, false, true).value_or("");
  // A later client may read a header version this server does not write: it
  // gets the newest one here, which says its own size.
  h.frame_header = int(r.integer("frame_header", 1, 255, false).value_or(1));
  if (r.failed()) return r.error();
  // Formats this server does not know are passed over, so a client may list
  // more than one server understands.
  if (const json::value* f = r.find("formats")) {
    const auto* list = f->if_array();
    if (!list || list->size() > max_formats) return "hello.formats: " + formats_rule;
    for (const json::value& e : *list) {
      if (!e.is_string() || e.get_string().size() > max_key_code_bytes)
        return "hello.formats: " + formats_rule;
      if (e.get_string() == "h264") h.takes_h264 = true;
    }
  }
  return h;
}

parsed parse_key(field_reader& r) {
  key_cmd k;
  k.code = r.string("code", max_key_code_bytes, true, false).value_or("");
  k.down = r.boolean("down", true).value_or(false);
  if (r.failed()) return r.error();
  return k;
}

parsed parse_keys(field_reader& r) {
  const std::string rule = "must be an array of at most " + std::to_string(max_keys_held) +
                           " non-empty strings of at most " + std::to_string(max_key_code_bytes) + " bytes";
  keys_cmd k;
  const json::value* v = r.find("down");
  if (!v || !v->is_array() || v->get_array().size() > max_keys_held) return "keys.down: " + rule;
  for (const json::value& e : v->get_array()) {
    if (!e.is_string() || e.get_string().empty() || e.get_string().size() > max_key_code_bytes)
      return "keys.down: " + rule;
    k.down.emplace_back(e.get_string());
  }
  return k;
}

parsed parse_look(field_reader& r) {
  look_cmd l;
  l.dyaw = r.number("dyaw", max_angle, false).value_or(0.0);
  l.dpitch = r.number("dpitch", max_angle, false).value_or(0.0);
  if (r.failed()) return r.error();
  return l;
}

parsed parse_set_camera(field_reader& r) {
  set_camera_cmd c;
  c.position = r.vector3("position", max_coordinate, false);
  c.yaw = r.number("yaw", max_angle, false);
  c.pitch = r.number("pitch", max_angle, false);
  if (r.failed()) return r.error();
  return c;
}

parsed parse_mode(field_reader& r) {
  const auto mode = r.string("mode", 8, true, false);
  if (r.failed() || (mode != "walk" && mode != "fly"))
    return std::string("mode.mode: must be \"walk\" or \"fly\"");
  return mode_cmd{*mode == "fly"};
}

parsed parse_handles(field_reader& r) {
  const auto name = r.string("kind", 16, true, false);
  const auto kind = name ? render::parse_handle_kind(*name) : std::nullopt;
  if (r.failed() || !kind)
    return std::string(R"(handles.kind: must be "translate", "rotate", "scale" or "none")");
  return handles_cmd{*kind};
}

parsed parse_view(field_reader& r) {
  view_cmd v;
  v.width = to_int(r.integer("width", min_view_width, max_view_width, false));
  v.height = to_int(r.integer("height", min_view_height, max_view_height, false));
  v.quality = to_int(r.integer("quality", 1, 100, false));
  v.max_fps = to_int(r.integer("max_fps", 1, max_max_fps, false));
  if (const json::value* f = r.find("format")) {
    const frame_format_spec* spec = f->is_string() ? find_frame_format(f->get_string()) : nullptr;
    if (spec)
      v.format = spec->format;
    else
      r.fail("format", "must be " + format_names());
  }
  if (r.failed()) return r.error();
  return v;
}

parsed parse_ack(field_reader& r) {
  const auto f = r.integer("frame", 1, std::numeric_limits<std::uint32_t>::max(), true);
  const auto held = r.integer("held_ms", 0, max_held_ms, false);
  if (r.failed()) return r.error();
  return ack_cmd{std::uint32_t(*f), std::uint32_t(held.value_or(0))};
}

// A list of object ids, each given once; the message's rule when it is not one.
std::variant<std::vector<std::string>, std::string> parse_ids(const json::value* v, std::string_view field) {
  const std::string rule = std::string(field) + ": must be an array of at most " +
                           std::to_string(max_lock_ids) + " non-empty strings of at most " +
                           std::to_string(max_id_bytes) + " bytes";
  if (!v || !v->is_array() || v->get_array().size() > max_lock_ids) return rule;
  std::vector<std::string> ids;
  for (const json::value& e : v->get_array()) {
    if (!e.is_string() || e.get_string().empty() || e.get_string().size() > max_id_bytes) return rule;
    std::string id(e.get_string());
    if (std::find(ids.begin(), ids.end(), id) == ids.end()) ids.push_back(std::move(id));
  }
  return ids;
}

// "ids" selects several objects; without it, "id" one (or, null, none).
parsed parse_select(field_reader& r) {
  select_cmd s;
  if (const json::value* v = r.find("ids")) {
    auto ids = parse_ids(v, "select.ids");
    if (auto* rule = std::get_if<std::string>(&ids)) return std::move(*rule);
    s.ids = std::get<std::vector<std::string>>(std::move(ids));
    if (!s.ids.empty()) s.id = s.ids.front();
    return s;
  }
  s.id = r.string("id", max_id_bytes, false, false);
  if (r.failed())
    return "select.id: must be null or a non-empty string of at most " + std::to_string(max_id_bytes) +
           " bytes";
  if (s.id) s.ids.push_back(*s.id);
  return s;
}

parsed parse_regenerate_link(field_reader& r) {
  const auto role = r.string("role", 16, true, false);
  if (r.failed() || (role != "editor" && role != "viewer"))
    return std::string("regenerate_link.role: must be \"editor\" or \"viewer\"");
  return regenerate_link_cmd{*role == "editor" ? participant_role::editor : participant_role::viewer};
}

parsed parse_remove_participant(field_reader& r) {
  const auto id = r.string("id", max_id_bytes, true, false);
  if (r.failed() || !id)
    return "remove_participant.id: must be a non-empty string of at most " + std::to_string(max_id_bytes) +
           " bytes";
  return remove_participant_cmd{*id};
}

parsed parse_pick(field_reader& r) {
  pick_cmd p;
  p.x = to_int(r.integer("x", 0, max_view_width - 1, true)).value_or(0);
  p.y = to_int(r.integer("y", 0, max_view_height - 1, true)).value_or(0);
  if (r.failed()) return r.error();
  return p;
}

parsed parse_lock(field_reader& r) {
  auto ids = parse_ids(r.find("ids"), "lock.ids");
  if (auto* rule = std::get_if<std::string>(&ids)) return std::move(*rule);
  return lock_cmd{std::get<std::vector<std::string>>(std::move(ids))};
}

parsed parse_hide(field_reader& r) {
  auto ids = parse_ids(r.find("ids"), "hide.ids");
  if (auto* rule = std::get_if<std::string>(&ids)) return std::move(*rule);
  return hide_cmd{std::get<std::vector<std::string>>(std::move(ids))};
}

parsed parse_unlock(field_reader& r) {
  const json::value* v = r.find("ids");
  if (!v) return unlock_cmd{};
  auto ids = parse_ids(v, "unlock.ids");
  if (auto* rule = std::get_if<std::string>(&ids)) return std::move(*rule);
  return unlock_cmd{std::get<std::vector<std::string>>(std::move(ids))};
}

parsed parse_history(field_reader& r) {
  history_cmd h;
  if (const auto before = r.integer("before", 1, INT64_MAX, false)) h.before = std::uint64_t(*before);
  h.limit = std::size_t(r.integer("limit", 1, max_history_limit, false).value_or(20));
  if (r.failed()) return r.error();
  return h;
}

// The whole message, checked by the level model when the session applies it.
parsed parse_edit(field_reader& r) {
  return edit_cmd{r.object()};
}

struct message_parser {
  std::string_view type;
  parsed (*parse)(field_reader&);
};
constexpr message_parser parsers[] = {
    {"hello", parse_hello},
    {"key", parse_key},
    {"keys", parse_keys},
    {"look", parse_look},
    {"set_camera", parse_set_camera},
    {"mode", parse_mode},
    {"handles", parse_handles},
    {"view", parse_view},
    {"ack", parse_ack},
    {"select", parse_select},
    {"pick", parse_pick},
    {"edit", parse_edit},
    {"lock", parse_lock},
    {"unlock", parse_unlock},
    {"hide", parse_hide},
    {"regenerate_link", parse_regenerate_link},
    {"remove_participant", parse_remove_participant},
    {"history", parse_history},
    {"keyframe", [](field_reader&) -> parsed { return keyframe_cmd{}; }},
};

}  // namespace

std::string_view to_string(error_kind kind) {
  static constexpr std::string_view names[] = {
      "bad_json",  "unknown_type",     "not_joined", "unauthorized", "forbidden",
      "not_found", "invalid_argument", "too_large",  "rate_limited", "asset_error",
      "conflict",  "internal",         "duplicate",  "full",         "read_only",
      "locked",    "unavailable",      "exists",     "compacted",
  };
  static_assert(std::size(names) == std::size_t(error_kind::compacted) + 1);
  return names[std::size_t(kind)];
}

std::string_view to_string(end_code code) {
  static constexpr std::string_view names[] = {"unauthorized", "link_regenerated", "full",    "too_large",
                                               "stopping",     "removed",          "replaced"};
  static_assert(std::size(names) == std::size_t(end_code::replaced) + 1);
  return names[std::size_t(code)];
}

parse_result parse_client_message(std::string_view text) {
  boost::system::error_code ec;
  const json::value root = json::parse(text, ec);
  if (ec) return protocol_error{error_kind::bad_json, "invalid JSON: " + ec.message(), std::nullopt};
  if (!root.is_object()) return protocol_error{error_kind::bad_json, "expected a JSON object", std::nullopt};
  const json::object& obj = root.get_object();

  field_reader top(obj, "message");
  std::optional<std::uint32_t> seq;
  if (top.find("seq")) {
    const auto s = as_integer(*top.find("seq"));
    if (!s || *s < 0 || *s > std::int64_t(std::numeric_limits<std::uint32_t>::max()))
      return protocol_error{error_kind::invalid_argument, "seq: must be an integer in 0..4294967295",
                            std::nullopt};
    seq = std::uint32_t(*s);
  }
  const json::value* type_value = obj.if_contains("type");
  if (!type_value || !type_value->is_string())
    return protocol_error{error_kind::bad_json, "type: must be a string", seq};
  const std::string_view type = type_value->get_string();

  field_reader r(obj, type);
  const auto parser = std::find_if(std::begin(parsers), std::end(parsers),
                                   [&](const message_parser& p) { return p.type == type; });
  if (parser == std::end(parsers)) {
    // Cut at a character boundary: the reply must stay valid UTF-8.
    std::size_t cut = std::min<std::size_t>(type.size(), 64);
    while (cut > 0 && cut < type.size() && (static_cast<unsigned char>(type[cut]) & 0xc0) == 0x80) --cut;
    std::string shown(type.substr(0, cut));
    return protocol_error{error_kind::unknown_type, "unknown message type \"" + shown + "\"", seq};
  }
  parsed result = parser->parse(r);
  if (auto* message = std::get_if<std::string>(&result))
    return protocol_error{error_kind::invalid_argument, std::move(*message), seq};
  return client_message{seq, std::move(std::get<command>(result))};
}

view_settings apply(view_settings view, const view_cmd& cmd) {
  if (cmd.width) view.width = *cmd.width;
  if (cmd.height) view.height = *cmd.height;
  if (cmd.format) view.format = *cmd.format;
  if (cmd.quality) view.quality = *cmd.quality;
  if (cmd.max_fps) view.max_fps = *cmd.max_fps;
  return view;
}

}  // namespace roomcast::server
