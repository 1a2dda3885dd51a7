#pragma once

#include <optional>
#include <span>
#include <string_view>

#include <boost/json/object.hpp>

#include "level/edit_ops.hpp"

namespace roomcast::level {

// The edit ops of docs/protocol.md "Editing", one entry each: every place
// that needs to know the ops (apply_edit, the session's dispatch, the fleet
// replica, the fuzz dictionary, the page's op list and the protocol doc,
// the last three checked by tests) reads this table. Adding an op is one
// entry here and the function that applies it.

// Who carries an op out. A document edit is a pure function of the level
// (apply_edit); the others need the session: its history (undo, redo) or
// the level files (load_level, save_level).
enum class op_handling { document, undo, redo, load_level, save_level, restore };

// What apply_edit hands an op's function.
struct op_call {
  const level_doc& level;
  const boost::json::object& op;
  id_counters& ids;
  const edit_context& ctx;
  bool trusted;  // an inverse made here (see apply_edit)
};

// Reads and checks the op's fields, and applies it to a copy of the level;
// the applied edit carries the op's inverse.
using op_function = edit_result (*)(const op_call&);

struct op_spec {
  std::string_view name;  // the "op" of an edit message
  op_handling handling;
  bool batchable;  // may stand in a batch's "ops"
  // What it changes: the object its "id" names (of kind "model", "light"
  // or "sprite"), "sun", "ambient", "level" (its own fields) or "group" (the
  // group of the objects its "ids" name); empty for the ops that change no one
  // object (load_level, save_level, undo, redo, batch).
  std::string_view target;
  // How the page's words for it go: "add", "update", "remove" or "set";
  // empty where target is.
  std::string_view action;
  op_function apply;  // document edits only
};

// Every op, in the order docs/protocol.md lists them.
std::span<const op_spec> op_table();
// The op named `name`, or nullptr.
const op_spec* find_op(std::string_view name);
// The string "op" of `op`, or nothing (absent, null or not a string).
std::optional<std::string_view> op_name(const boost::json::object& op);
// The op `op` names, or nullptr.
const op_spec* op_of(const boost::json::object& op);

}  // namespace roomcast::level
