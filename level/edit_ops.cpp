#include "level/edit_ops.hpp"

#include <algorithm>
#include <array>
#include <charconv>
#include <optional>
#include <span>
#include <type_traits>
#include <utility>

#include "level/edit_op_functions.hpp"
#include "level/level_reader.hpp"
#include "level/level_writer.hpp"

namespace roomcast::level {
namespace {

namespace json = boost::json;

edit_failure invalid(std::string message) {
  return {edit_error::invalid_argument, std::move(message)};
}

// A present, non-null field, or nullptr (null counts as absent, as in level files).
const json::value* present(const json::object& o, std::string_view key) {
  const json::value* v = o.if_contains(key);
  return v && !v->is_null() ? v : nullptr;
}

// The fields of `op` named in `keys` that are present, laid over `base`.
json::object overlay(json::object base, const json::object& op, std::span<const std::string_view> keys) {
  for (std::string_view k : keys)
    if (const json::value* v = present(op, k)) base[k] = *v;
  return base;
}

json::object with_op(std::string_view name, json::object fields) {
  json::object out;
  out["op"] = name;
  for (auto& entry : fields) out[entry.key()] = std::move(entry.value());
  return out;
}

// The asset an object names, loaded (or found loaded); `field` names it in
// messages. A name that may not be used is an invalid argument, a file that
// does not load an asset error.
template <class Asset>
std::optional<edit_failure> check_asset(const asset_store::named_asset<Asset>& named,
                                        std::string_view field) {
  if (named.asset) return std::nullopt;
  return edit_failure{named.bad_name ? edit_error::invalid_argument : edit_error::asset_error,
                      std::string(field) + ": " + named.message};
}

std::optional<edit_failure> check_model_texture(const model_doc& d, const edit_context& ctx) {
  if (d.texture.empty()) return std::nullopt;
  return check_asset(ctx.assets.level_model_texture(ctx.level_dir, d.texture), "texture");
}
std::optional<edit_failure> check_model_files(const model_doc& d, const edit_context& ctx) {
  if (auto failure = check_asset(ctx.assets.level_mesh(ctx.level_dir, d.asset), "asset")) return failure;
  return check_model_texture(d, ctx);
}
// An update may change only the texture override of the files a model names.
std::optional<edit_failure> check_model_update(const model_doc& old, const model_doc& d,
                                               const edit_context& ctx) {
  return old.texture == d.texture ? std::nullopt : check_model_texture(d, ctx);
}
template <class Doc>
std::optional<edit_failure> check_no_update(const Doc&, const Doc&, const edit_context&) {
  return std::nullopt;
}
std::optional<edit_failure> check_sprite_files(const sprite_doc& d, const edit_context& ctx) {
  return check_asset(ctx.assets.level_texture(ctx.level_dir, d.texture), "texture");
}
std::optional<edit_failure> check_no_files(const light_doc&, const edit_context&) {
  return std::nullopt;
}

// What each kind of object needs: its noun and id letter, its list in the
// document and the most it may hold, its fields, how to read, write and
// check one.
template <class Doc>
struct object_kind {
  const char* noun;
  char letter;
  std::vector<Doc> level_doc::*list;
  std::size_t limit;
  // Every field an add reads. The first `required` must be present in an
  // add; the first `fixed` (the file a model or sprite shows) an update
  // cannot change.
  std::span<const std::string_view> fields;
  std::size_t required, fixed;
  result<Doc> (*read)(const json::object&);
  json::object (*write)(const Doc&);
  std::optional<edit_failure> (*check_files)(const Doc&, const edit_context&);
  // What an update must check of the files it changes (old, new).
  std::optional<edit_failure> (*check_update)(const Doc&, const Doc&, const edit_context&);
  // The field an update clears with null (a sprite's target, a model's
  // texture); empty: none.
  std::string_view clearable;

  std::span<const std::string_view> updatable() const { return fields.subspan(fixed); }
};

constexpr std::array<std::string_view, 13> model_fields{
    "asset",   "position",     "rotation", "scale", "color", "pivot", "backface_cull",
    "collide", "cast_shadows", "texture",  "name",  "group", "frozen"};
constexpr std::array<std::string_view, 11> sprite_fields{
    "texture", "position", "size", "target", "speed", "loop", "billboard", "yaw", "name", "group", "frozen"};
constexpr std::array<std::string_view, 6> light_fields{"position", "power", "color",
                                                       "name",     "group", "frozen"};

const object_kind<model_doc> model_kind{
    "model",           'm',           &level_doc::models, max_models,         model_fields, 1, 1,
    read_model_object, model_to_json, check_model_files,  check_model_update, "texture"};
const object_kind<sprite_doc> sprite_kind{"sprite",
                                          's',
                                          &level_doc::sprites,
                                          max_sprites,
                                          sprite_fields,
                                          2,
                                          1,
                                          read_sprite_object,
                                          sprite_to_json,
                                          check_sprite_files,
                                          check_no_update<sprite_doc>,
                                          "target"};
const object_kind<light_doc> light_kind{"light",
                                        'l',
                                        &level_doc::lights,
                                        max_lights,
                                        light_fields,
                                        1,
                                        0,
                                        read_light_object,
                                        light_to_json,
                                        check_no_files,
                                        check_no_update<light_doc>,
                                        {}};

bool id_in_use(const level_doc& level, std::string_view id) {
  const auto same = [&](const auto& d) { return d.id == id; };
  return std::any_of(level.models.begin(), level.models.end(), same) ||
         std::any_of(level.sprites.begin(), level.sprites.end(), same) ||
         std::any_of(level.lights.begin(), level.lights.end(), same);
}

// The index of the object the op's "id" names, or why there is none.
template <class Doc>
std::variant<std::size_t, edit_failure> find_target(const object_kind<Doc>& kind, const level_doc& level,
                                                    const json::object& op) {
  const json::value* v = present(op, "id");
  if (!v) return invalid("id: required");
  const json::string* s = v->if_string();
  if (!s || s->empty()) return invalid("id: expected a non-empty string");
  const auto& docs = level.*kind.list;
  const auto it = std::find_if(docs.begin(), docs.end(), [&](const auto& d) { return d.id == *s; });
  if (it == docs.end())
    return edit_failure{edit_error::not_found, "id: no " + std::string(kind.noun) + " \"" +
                                                   std::string(s->data(), s->size()) + "\""};
  return std::size_t(it - docs.begin());
}

// An edit of `level`, to fill in: the document to change is a copy of it.
applied_edit edit_of(const level_doc& level, std::string target, std::string verb) {
  applied_edit out;
  out.level = level;
  out.changes.push_back({std::move(target), std::move(verb)});
  return out;
}

template <class Doc>
edit_result add_op(const object_kind<Doc>& kind, const level_doc& level, const json::object& op,
                   id_counters& ids, const edit_context& ctx, bool trusted) {
  const auto& docs = level.*kind.list;
  if (docs.size() >= kind.limit)
    return invalid("a level holds at most " + std::to_string(kind.limit) + " " + kind.noun + "s");
  for (std::string_view k : kind.fields.first(kind.required))
    if (!present(op, k)) return invalid(std::string(k) + ": required");
  auto d = kind.read(overlay({}, op, kind.fields));
  if (!d) return invalid(d.message());
  if (auto failure = kind.check_files(*d, ctx)) return *failure;

  // An undo puts a removed object back under its old id and at its old place.
  std::size_t index = docs.size();
  if (trusted) {
    if (const json::value* id = present(op, "id");
        id && id->is_string() && !id_in_use(level, id->as_string()))
      d->id = std::string(id->as_string());
    if (const json::value* at = present(op, "index")) {
      json::error_code ec;
      const auto n = at->to_number<std::uint64_t>(ec);
      if (!ec) index = std::size_t(std::min<std::uint64_t>(docs.size(), n));
    }
  }
  if (d->id.empty()) d->id = ids.next(kind.letter, level);
  ids.observe(d->id);

  applied_edit out = edit_of(level, d->id, "added");
  auto& list = out.level.*kind.list;
  list.insert(list.begin() + std::ptrdiff_t(index), *d);
  out.op = with_op(json::string_view(op.at("op").as_string()), kind.write(*d));
  // Clients keep the lists in the server's order: say where it went.
  if (index != docs.size()) out.op["index"] = std::uint64_t(index);
  out.inverse = with_op(std::string("remove_") + kind.noun, json::object{{"id", d->id}});
  return out;
}

// "moved" where the position changed: the words a conflict message uses.
std::string update_verb(const json::object& op) {
  if (present(op, "position") || present(op, "target")) return "moved";
  if (present(op, "rotation")) return "rotated";
  if (present(op, "scale")) return "scaled";
  return "changed";
}

// Where only one of an update and its inverse writes `key`, the other sets
// it to `fallback`, the value a document without the field has.
void say_default(applied_edit& out, std::string_view key, json::value fallback) {
  if (out.op.contains(key) == out.inverse.contains(key)) return;
  (out.op.contains(key) ? out.inverse : out.op)[key] = std::move(fallback);
}

// Update and remove change the object at `index`, the one the op's "id" names.
template <class Doc>
edit_result update_op(const object_kind<Doc>& kind, const level_doc& level, const json::object& op,
                      std::size_t index, const edit_context& ctx) {
  const Doc& old = (level.*kind.list)[index];
  json::object fields = overlay(kind.write(old), op, kind.updatable());
  // Null clears the field (it stops a sprite, takes a model's texture off).
  if (const json::value* v = kind.clearable.empty() ? nullptr : op.if_contains(kind.clearable);
      v && v->is_null())
    fields.erase(kind.clearable);
  auto d = kind.read(fields);
  if (!d) return invalid(d.message());
  d->id = old.id;
  if (auto failure = kind.check_update(old, *d, ctx)) return *failure;

  applied_edit out = edit_of(level, old.id, update_verb(op));
  out.updates_only = true;
  (out.level.*kind.list)[index] = *d;
  const std::string name = std::string("update_") + kind.noun;
  out.op = with_op(name, kind.write(*d));
  out.inverse = with_op(name, kind.write(old));
  // A field written only when it is not its default (a name, a group, a
  // model's texture, ...): where one side has it and the other not, the other
  // says its default, so that the op and its undo both set it.
  for (auto& [key, fallback] : omitted_defaults(kind.noun)) say_default(out, key, std::move(fallback));
  return out;
}

template <class Doc>
edit_result remove_op(const object_kind<Doc>& kind, const level_doc& level, std::size_t index) {
  const Doc& old = (level.*kind.list)[index];
  applied_edit out = edit_of(level, old.id, "removed");
  out.op = with_op(std::string("remove_") + kind.noun, json::object{{"id", old.id}});
  out.inverse = with_op(std::string("add_") + kind.noun, kind.write(old));
  out.inverse["index"] = std::int64_t(index);
  auto& list = out.level.*kind.list;
  list.erase(list.begin() + std::ptrdiff_t(index));
  return out;
}

// An update or a remove of the object of `kind` that the op's "id" names.
template <class Doc, class F>
edit_result on_target(const object_kind<Doc>& kind, const op_call& c, F&& f) {
  auto found = find_target(kind, c.level, c.op);
  if (auto* failure = std::get_if<edit_failure>(&found)) return *failure;
  return f(std::get<std::size_t>(found));
}

edit_result set_sun_op(const level_doc& level, const json::object& op, bool trusted) {
  applied_edit out = edit_of(level, "sun", "changed");
  out.inverse = level.sun ? with_op("set_sun", sun_to_json(*level.sun))
                          : json::object{{"op", "set_sun"}, {"remove", true}};
  if (const json::value* r = present(op, "remove"); trusted && r && r->is_bool() && r->as_bool()) {
    // Only an undo turns the sun off: the level had none before.
    out.level.sun.reset();
    out.op = {{"op", "set_sun"}, {"remove", true}};
    return out;
  }
  static constexpr std::array<std::string_view, 3> fields{"direction", "power", "color"};
  auto sun = read_sun_object(overlay(sun_to_json(level.sun.value_or(sun_doc{})), op, fields));
  if (!sun) return invalid(sun.message());
  out.level.sun = *sun;
  out.op = with_op("set_sun", sun_to_json(*sun));
  return out;
}

edit_result set_ambient_op(const level_doc& level, const json::object& op) {
  const json::value* v = present(op, "ambient");
  if (!v) return invalid("ambient: required");
  auto ambient = read_ambient_value(*v);
  if (!ambient) return invalid(ambient.message());
  applied_edit out = edit_of(level, "ambient", "changed");
  out.level.ambient = *ambient;
  // The document's own value, written as scene_to_json writes it.
  out.op = {{"op", "set_ambient"}, {"ambient", ambient_to_json(out.level.ambient)}};
  out.inverse = {{"op", "set_ambient"}, {"ambient", ambient_to_json(level.ambient)}};
  return out;
}

// The level's own fields: any of them given, the rest kept; the applied op
// and its inverse carry all of them.
edit_result set_level_op(const level_doc& level, const json::object& op) {
  static constexpr std::array<std::string_view, 6> fields{"name", "ambient",    "spawn",
                                                          "fov",  "background", "shadows"};
  if (std::none_of(fields.begin(), fields.end(), [&](std::string_view k) { return present(op, k); }))
    return invalid("set_level: expected at least one of name, ambient, spawn, fov, background, shadows");
  auto next = read_level_settings(overlay({}, op, fields), level);
  if (!next) return invalid(next.message());
  applied_edit out = edit_of(level, "level", "changed");
  out.level = std::move(*next);
  out.op = with_op("set_level", level_settings_to_json(out.level));
  out.inverse = with_op("set_level", level_settings_to_json(level));
  return out;
}

// The group of the object `id` names, to set: nullptr for an unknown id.
std::string* group_of(level_doc& level, std::string_view id) {
  const auto find = [&](auto& docs) -> std::string* {
    for (auto& d : docs)
      if (d.id == id) return &d.group;
    return nullptr;
  };
  if (std::string* g = find(level.models)) return g;
  if (std::string* g = find(level.lights)) return g;
  return find(level.sprites);
}

// The ids of a group op, each once, or why they will not do.
std::variant<std::vector<std::string>, edit_failure> group_ids(const json::object& op) {
  const json::value* v = present(op, "ids");
  if (!v) return invalid("ids: required");
  const json::array* a = v->if_array();
  if (!a || a->empty() || a->size() > max_batch_ops)
    return invalid("ids: expected an array of 1.." + std::to_string(max_batch_ops) + " object ids");
  std::vector<std::string> ids;
  for (const json::value& e : *a) {
    const json::string* s = e.if_string();
    if (!s || s->empty()) return invalid("ids: expected an array of non-empty strings");
    if (std::find(ids.begin(), ids.end(), *s) == ids.end()) ids.emplace_back(*s);
  }
  return ids;
}

json::object group_op_json(const std::vector<std::string>& ids, const std::string& group) {
  json::array a;
  for (const std::string& id : ids) a.emplace_back(id);
  return {{"op", "group"}, {"ids", std::move(a)}, {"group", group}};
}

// Puts the objects `ids` names in `group` (empty: in none). The inverse puts
// each back in the group it was in: one group op, or a batch of one per
// group they came from.
edit_result group_op(const level_doc& level, const json::object& op) {
  auto listed = group_ids(op);
  if (auto* f = std::get_if<edit_failure>(&listed)) return *f;
  const auto& ids = std::get<std::vector<std::string>>(listed);
  const json::value* g = op.if_contains("group");
  const json::string* name = g ? g->if_string() : nullptr;
  if (!name) return invalid("group: required, a string (\"\" takes the objects out of their group)");
  if (name->size() > max_object_name_bytes)
    return invalid("group: at most " + std::to_string(max_object_name_bytes) + " bytes");
  applied_edit out;
  out.level = level;
  std::vector<std::pair<std::string, std::vector<std::string>>> before;  // old group, its ids
  for (const std::string& id : ids) {
    std::string* group = group_of(out.level, id);
    if (!group) return edit_failure{edit_error::not_found, "ids: no object \"" + id + "\""};
    auto it = std::find_if(before.begin(), before.end(), [&](const auto& b) { return b.first == *group; });
    if (it == before.end()) it = before.insert(before.end(), {*group, {}});
    it->second.push_back(id);
    *group = std::string(*name);
    out.changes.push_back({id, name->empty() ? "ungrouped" : "grouped"});
  }
  out.op = group_op_json(ids, std::string(*name));
  if (before.size() == 1) {
    out.inverse = group_op_json(ids, before.front().first);
  } else {
    json::array members;
    for (const auto& [old, of] : before) members.push_back(group_op_json(of, old));
    out.inverse = {{"op", "batch"}, {"ops", std::move(members)}};
  }
  return out;
}

}  // namespace

void id_counters::observe(std::string_view id) {
  if (id.size() < 2 || (id[0] != 'm' && id[0] != 'l' && id[0] != 's')) return;
  std::uint64_t n = 0;
  const char* end = id.data() + id.size();
  auto [ptr, ec] = std::from_chars(id.data() + 1, end, n);
  if (ec != std::errc{} || ptr != end || n == UINT64_MAX) return;
  std::uint64_t& c = counter(id[0]);
  c = std::max(c, n + 1);
}

void id_counters::observe(const level_doc& level) {
  for (const auto& m : level.models) observe(m.id);
  for (const auto& s : level.sprites) observe(s.id);
  for (const auto& l : level.lights) observe(l.id);
}

std::string id_counters::next(char letter, const level_doc& level) {
  std::uint64_t& c = counter(letter);
  std::string id = letter + std::to_string(c++);
  while (id_in_use(level, id)) id = letter + std::to_string(c++);
  return id;
}

std::uint64_t& id_counters::counter(char letter) {
  return letter == 'm' ? model_ : letter == 'l' ? light_ : sprite_;
}

namespace {

// f(the object_kind of `noun`).
template <class F>
edit_result with_kind(object_noun noun, F&& f) {
  switch (noun) {
    case object_noun::model:
      return f(model_kind);
    case object_noun::light:
      return f(light_kind);
    case object_noun::sprite:
      break;
  }
  return f(sprite_kind);
}

}  // namespace

edit_result add_object(object_noun noun, const op_call& c) {
  return with_kind(noun,
                   [&](const auto& kind) { return add_op(kind, c.level, c.op, c.ids, c.ctx, c.trusted); });
}
edit_result update_object(object_noun noun, const op_call& c) {
  return with_kind(noun, [&](const auto& kind) {
    return on_target(kind, c, [&](std::size_t i) { return update_op(kind, c.level, c.op, i, c.ctx); });
  });
}
edit_result remove_object(object_noun noun, const op_call& c) {
  return with_kind(noun, [&](const auto& kind) {
    return on_target(kind, c, [&](std::size_t i) { return remove_op(kind, c.level, i); });
  });
}
edit_result set_sun(const op_call& c) {
  return set_sun_op(c.level, c.op, c.trusted);
}
edit_result set_ambient(const op_call& c) {
  return set_ambient_op(c.level, c.op);
}
edit_result set_level(const op_call& c) {
  return set_level_op(c.level, c.op);
}
edit_result group(const op_call& c) {
  return group_op(c.level, c.op);
}

namespace {

// The op `name` names, applied; ops the session handles are refused here.
edit_result apply_named(std::string_view name, const op_call& c) {
  const op_spec* spec = find_op(name);
  if (!spec) return invalid("op: unknown op \"" + std::string(name) + "\"");
  if (spec->handling != op_handling::document)
    return invalid("op: \"" + std::string(name) +
                   "\" is not an edit of the document: the session handles it");
  return spec->apply(c);
}

// How a failing member is named: "ops[3] (update_model m7)".
std::string member_label(std::size_t i, const json::object& member) {
  std::string label = "ops[" + std::to_string(i) + "]";
  const auto name = op_name(member);
  if (!name) return label;
  label += " (" + std::string(*name);
  if (const json::value* id = present(member, "id"); id && id->is_string())
    label += " " + std::string(id->get_string().data(), std::min<std::size_t>(id->get_string().size(), 64));
  return label + ")";
}

// Why a member may not be in a batch, or nothing: the ops the table says
// may not (those that are not edits of the document, and batches) stay out.
std::optional<edit_failure> check_member(const json::value& v) {
  const json::object* member = v.if_object();
  if (!member) return invalid("expected an object");
  const auto name = op_name(*member);
  if (!name) return invalid(present(*member, "op") ? "op: expected a string" : "op: required");
  if (const op_spec* spec = find_op(*name); spec && !spec->batchable)
    return invalid("op: \"" + std::string(*name) + "\" cannot be in a batch");
  return std::nullopt;
}

// The members of a batch, or why they will not do.
// The limit is for clients: an undo step made of a long hold may hold more.
std::variant<const json::array*, edit_failure> batch_members(const json::object& op, bool trusted) {
  const json::value* v = present(op, "ops");
  if (!v) return invalid("ops: required");
  const json::array* ops = v->if_array();
  if (!ops) return invalid("ops: expected an array of ops");
  if (ops->empty()) return invalid("ops: an empty batch changes nothing");
  if (ops->size() > max_batch_ops && !trusted)
    return invalid("ops: a batch holds at most " + std::to_string(max_batch_ops) + " ops, not " +
                   std::to_string(ops->size()));
  return ops;
}

}  // namespace

// The first refusal of a member refuses the whole batch, named by its member.
edit_result batch(const op_call& c) {
  const auto& [level, op, ids, ctx, trusted] = c;
  auto members = batch_members(op, trusted);
  if (auto* f = std::get_if<edit_failure>(&members)) return *f;
  const json::array& ops = *std::get<const json::array*>(members);
  applied_edit out;
  out.level = level;
  out.updates_only = true;
  json::array applied, inverses;
  for (std::size_t i = 0; i < ops.size(); ++i) {
    std::optional<edit_failure> bad = check_member(ops[i]);
    edit_result r =
        bad ? edit_result(*bad)
            : apply_named(*op_name(ops[i].get_object()), {out.level, ops[i].get_object(), ids, ctx, trusted});
    if (auto* f = std::get_if<edit_failure>(&r)) {
      const std::string label =
          ops[i].is_object() ? member_label(i, ops[i].get_object()) : member_label(i, {});
      return edit_failure{f->code, label + ": " + f->message};
    }
    auto& a = std::get<applied_edit>(r);
    out.level = std::move(a.level);
    out.updates_only = out.updates_only && a.updates_only;
    for (auto& change : a.changes) out.changes.push_back(std::move(change));
    applied.push_back(std::move(a.op));
    // A member whose inverse is a batch (a group op's, of objects from
    // several groups) gives its members, since no batch holds a batch: in
    // reverse, as they come out in order once the whole list is reversed.
    if (op_name(a.inverse) == "batch") {
      json::array& members = a.inverse.at("ops").as_array();
      for (auto it = members.rbegin(); it != members.rend(); ++it) inverses.push_back(std::move(*it));
    } else {
      inverses.push_back(std::move(a.inverse));
    }
  }
  // Undone last member first, so each inverse meets the document its member left.
  std::reverse(inverses.begin(), inverses.end());
  out.op = {{"op", "batch"}, {"ops", std::move(applied)}};
  out.inverse = {{"op", "batch"}, {"ops", std::move(inverses)}};
  return out;
}

edit_result apply_edit(const level_doc& level, const json::object& op, id_counters& ids,
                       const edit_context& ctx, bool trusted) {
  const json::value* name_value = present(op, "op");
  if (!name_value) return invalid("op: required");
  const auto name = op_name(op);
  if (!name) return invalid("op: expected a string");
  // Work on a copy of the counters so that a refused op uses up no id.
  id_counters next = ids;
  edit_result r = apply_named(*name, {level, op, next, ctx, trusted});
  if (std::holds_alternative<applied_edit>(r)) ids = next;
  return r;
}

}  // namespace roomcast::level
