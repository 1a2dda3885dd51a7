#pragma once

#include <cstdint>
#include <filesystem>
#include <string>
#include <string_view>
#include <variant>
#include <vector>

#include <boost/json/object.hpp>

#include "level/asset_store.hpp"
#include "level/level.hpp"

namespace roomcast::level {

// The edit ops of docs/protocol.md "Editing", as pure functions of a level
// document: validate an op, apply it to a copy, and say how to undo it. The
// session numbers, journals and broadcasts what comes out; nothing here knows
// of clients or sockets.
//
// Fields are checked with the level file's own rules (read_model_object and
// its siblings), so an edit can never make a document a file could not hold.
// Unknown fields of an op are ignored, as parse_client_message ignores them;
// a null field counts as absent, except update_sprite's "target": null, which
// stops the sprite, and update_model's "texture": null, which takes the
// model's texture override off.

enum class edit_error { invalid_argument, not_found, asset_error };

struct edit_failure {
  edit_error code = edit_error::invalid_argument;
  std::string message;  // names the field and the rule: "power: must be ..."
};

// The ids a session hands out: "m<N>", "l<N>", "s<N>", each number above any
// id of that letter ever seen, so an id is never reused within a session even
// after its object is gone. Lives as long as the session.
class id_counters {
 public:
  void observe(std::string_view id);
  void observe(const level_doc& level);
  // The next free id for `letter` ('m', 'l' or 's'), skipping any in `level`.
  std::string next(char letter, const level_doc& level);

 private:
  std::uint64_t& counter(char letter);
  std::uint64_t model_ = 1, light_ = 1, sprite_ = 1;
};

// Where asset paths of a session's level are resolved and loaded.
struct edit_context {
  asset_store& assets;
  std::filesystem::path level_dir;  // paths in the document are relative to it
};

// One thing an op changed, and how.
struct edit_change {
  std::string target;  // an object's id, "sun", "ambient" or "level"
  std::string verb;    // for messages: "added", "moved", "changed", "removed"
};

struct applied_edit {
  boost::json::object op;       // as broadcast: the op, its id and every field of the result
  boost::json::object inverse;  // the op that takes `level` back to the document before
  level_doc level;              // the document after the op
  // What it changed: one entry per object (a group op's, a batch's members'), in order.
  std::vector<edit_change> changes;
  bool updates_only = false;  // every change an update_* (an edit that may join an undo step)
};

// The most members a batch op may hold.
inline constexpr std::size_t max_batch_ops = 1000;

using edit_result = std::variant<applied_edit, edit_failure>;

// Applies `op` (an "edit" message or an op made here) to `level`, by the
// function the op table (level/op_table.hpp) names for it; an op the
// session handles (undo, load_level, ...) is refused. On failure
// nothing changes, `ids` included. `trusted` marks an inverse this module
// made (undo and redo): only then may an add carry the "id" and "index" that
// put a removed object back where it was, and set_sun carry "remove": true.
// A "batch" op applies its "ops" in order, all or none (docs/protocol.md).
edit_result apply_edit(const level_doc& level, const boost::json::object& op, id_counters& ids,
                       const edit_context& ctx, bool trusted = false);

}  // namespace roomcast::level
