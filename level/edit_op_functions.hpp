#pragma once

#include "level/op_table.hpp"

namespace roomcast::level {

// The functions of the op table's document edits (level/op_table.cpp),
// made in edit_ops.cpp: each reads and checks its op's fields with the
// level file's rules, and returns the applied op and its inverse.

// The three kinds of object an op may add, update or remove, each with its
// three ops.
enum class object_noun { model, light, sprite };
edit_result add_object(object_noun noun, const op_call& c);
edit_result update_object(object_noun noun, const op_call& c);
edit_result remove_object(object_noun noun, const op_call& c);
// The table's entries for them: object_add<object_noun::model> is add_model.
template <object_noun N>
edit_result object_add(const op_call& c) {
  return add_object(N, c);
}
template <object_noun N>
edit_result object_update(const op_call& c) {
  return update_object(N, c);
}
template <object_noun N>
edit_result object_remove(const op_call& c) {
  return remove_object(N, c);
}

edit_result set_sun(const op_call& c);
edit_result set_ambient(const op_call& c);
// The level's own fields: name, ambient, spawn, fov, background, shadows.
edit_result set_level(const op_call& c);
// Puts objects in a group (a folder in the outliner), or in none.
edit_result group(const op_call& c);
// Each member applied to the document the one before it left, all or none.
edit_result batch(const op_call& c);

}  // namespace roomcast::level
