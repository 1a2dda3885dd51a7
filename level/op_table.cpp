#include "level/op_table.hpp"

#include <algorithm>
#include <array>

#include "level/edit_op_functions.hpp"

namespace roomcast::level {
namespace {

using h = op_handling;
using o = object_noun;

// docs/protocol.md "Editing" lists them in this order (a test compares).
constexpr std::array<op_spec, 19> ops{{
    {"add_model", h::document, true, "model", "add", object_add<o::model>},
    {"update_model", h::document, true, "model", "update", object_update<o::model>},
    {"remove_model", h::document, true, "model", "remove", object_remove<o::model>},
    {"add_light", h::document, true, "light", "add", object_add<o::light>},
    {"update_light", h::document, true, "light", "update", object_update<o::light>},
    {"remove_light", h::document, true, "light", "remove", object_remove<o::light>},
    {"set_sun", h::document, true, "sun", "set", set_sun},
    {"set_ambient", h::document, true, "ambient", "set", set_ambient},
    {"set_level", h::document, true, "level", "set", set_level},
    {"add_sprite", h::document, true, "sprite", "add", object_add<o::sprite>},
    {"update_sprite", h::document, true, "sprite", "update", object_update<o::sprite>},
    {"remove_sprite", h::document, true, "sprite", "remove", object_remove<o::sprite>},
    {"group", h::document, true, "group", "set", group},
    {"load_level", h::load_level, false, "", "", nullptr},
    {"save_level", h::save_level, false, "", "", nullptr},
    {"undo", h::undo, false, "", "", nullptr},
    {"redo", h::redo, false, "", "", nullptr},
    {"restore", h::restore, false, "", "", nullptr},
    // A batch is a document edit (apply_edit applies its members) that no
    // batch may hold.
    {"batch", h::document, false, "", "", batch},
}};

}  // namespace

std::span<const op_spec> op_table() {
  return ops;
}

const op_spec* find_op(std::string_view name) {
  const auto it = std::find_if(ops.begin(), ops.end(), [&](const op_spec& s) { return s.name == name; });
  return it == ops.end() ? nullptr : &*it;
}

std::optional<std::string_view> op_name(const boost::json::object& op) {
  const boost::json::value* v = op.if_contains("op");
  if (!v || !v->is_string()) return std::nullopt;
  return std::string_view(v->get_string().data(), v->get_string().size());
}

const op_spec* op_of(const boost::json::object& op) {
  const auto name = op_name(op);
  return name ? find_op(*name) : nullptr;
}

}  // namespace roomcast::level
