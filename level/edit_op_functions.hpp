#pragma once

#include "level/op_table.hpp"

namespace roomcast::level {

// The functions of the op table's document edits (level/op_table.cpp),
// made in edit_ops.cpp: each reads and checks its op's fields with the
// level file's rules, and returns the applied op and its inverse.
edit_result add_model(const op_call& c);
edit_result update_model(const op_call& c);
edit_result remove_model(const op_call& c);
edit_result add_light(const op_call& c);
edit_result update_light(const op_call& c);
edit_result remove_light(const op_call& c);
edit_result set_sun(const op_call& c);
edit_result set_ambient(const op_call& c);
edit_result add_sprite(const op_call& c);
edit_result update_sprite(const op_call& c);
edit_result remove_sprite(const op_call& c);
// Each member applied to the document the one before it left, all or none.
edit_result batch(const op_call& c);

}  // namespace roomcast::level
