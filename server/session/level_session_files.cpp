// Loading and saving level files for a level_session: load_level replaces
// the whole level, save_level writes it (see level_session.hpp).
#include "server/session/level_session.hpp"

#include <spdlog/spdlog.h>
#include <boost/json/serialize.hpp>

#include "level/level_files.hpp"
#include "level/level_writer.hpp"
#include "level/names.hpp"

namespace roomcast::server {
namespace {

namespace json = boost::json;

error_kind to_kind(level::open_error e) {
  switch (e) {
    case level::open_error::not_found:
      return error_kind::not_found;
    case level::open_error::asset_error:
      return error_kind::asset_error;
    case level::open_error::too_large:
      return error_kind::too_large;
    case level::open_error::invalid_name:
    case level::open_error::invalid_level:
      break;
  }
  return error_kind::invalid_argument;
}

}  // namespace

// Replaces the whole level with a level file or a bare OBJ. Edits made
// before cannot be undone across it (their ids may mean other objects now),
// so every participant's history starts afresh, and everyone's camera goes to
// the new spawn.
void level_session::do_load_level(participant& p, const json::object& op, std::optional<std::uint32_t> re) {
  const json::value* field = op.if_contains("level");
  if (!field || field->is_null()) return reply_error(p, error_kind::invalid_argument, "level: required", re);
  if (!field->is_string())
    return reply_error(p, error_kind::invalid_argument, "level: must be a level name or an OBJ asset path",
                       re);
  const std::string name(field->get_string());
  const std::filesystem::path& root = assets_.root();
  // The rule of --level and POST /api/sessions too (level/names.hpp).
  auto found = level::find_level(root, name);
  if (auto* f = std::get_if<level::open_failure>(&found))
    return reply_error(p, to_kind(f->code), "level: " + f->message, re);
  const auto& where = std::get<level::level_location>(found);
  const std::filesystem::path file = where.file;
  auto opened = level::open_session_level(file, assets_, max_level_triangles_);
  if (auto* f = std::get_if<level::open_failure>(&opened))
    return reply_error(p, to_kind(f->code), "level: " + f->message, re);
  std::optional<std::filesystem::path> level_file;
  if (!where.bare_obj) level_file = file;
  replace_level(p, name, std::move(std::get<level::session_level>(opened)), std::move(level_file), re);
}

// Makes `next` (loaded as `name`) the session's level.
void level_session::replace_level(participant& p, const std::string& name, level::session_level next,
                                  std::optional<std::filesystem::path> level_file,
                                  std::optional<std::uint32_t> re) {
  log_warnings(next.warnings);
  // The journal holds ops, not whole levels: a load starts a new snapshot.
  if (auto refused = log_->new_level(op_seq_ + 1, next.level, level_file, p.id))
    return reply_error(p, refused->kind, refused->message, re);
  level_ = std::move(next.level);
  saved_ = level_;
  level_file_ = std::move(level_file);
  ids_.observe(level_);
  ++level_generation_;
  ++op_seq_;
  history_.forget_changes();
  participants_.start_afresh(level_.spawn);
  for (auto& [id, r] : remote_) r.who.locks.clear();  // fleet mode: other nodes' participants
  tracks_.clear();
  install_scene(std::move(next.scene), level::level_doc{});
  if (auto w = scene_.spawn_warning()) log_warnings({*w});
  update_summary();
  spdlog::info("session {}: {} loaded level {} ({} models, {} sprites, {} lights)", name_, p.id, name,
               level_.models.size(), level_.sprites.size(), level_.lights.size());

  json::object out;
  out["op"] = "load_level";
  out["level"] = name;
  out["scene"] = level::scene_to_json(level_);
  // What came before is another level: the history cannot restore to it.
  note_op(p.id, json::object{{"op", "load_level"}, {"level", name}});
  op_history_.rebase(op_seq_, level_);
  broadcast_applied(p.id, std::move(out), re);
  broadcast_presence();
}

// Why a save as may not write `file`: another level's file is replaced only
// when the request says "overwrite": true; the session's own file always.
std::optional<std::string> level_session::overwrite_refusal(const json::object& op,
                                                            const std::filesystem::path& file,
                                                            const std::string& name) const {
  const json::value* overwrite = op.if_contains("overwrite");
  if (overwrite && overwrite->is_bool() && overwrite->get_bool()) return std::nullopt;
  std::error_code ec;
  if (!std::filesystem::exists(file, ec)) return std::nullopt;
  if (level_file_ && std::filesystem::equivalent(file, *level_file_, ec)) return std::nullopt;
  return "level: \"" + name + "\" exists; save with \"overwrite\": true to replace it";
}

// Writes the level file atomically, keeping the previous version as .bak
// (write_level_file). "Save as" writes a level in the levels folder under the
// new name, which is then where later saves go.
void level_session::do_save_level(participant& p, const json::object& op, std::optional<std::uint32_t> re) {
  const std::filesystem::path& root = assets_.root();
  const json::value* field = op.if_contains("level");
  std::filesystem::path file;
  level::level_doc doc = level_;
  if (field && !field->is_null()) {
    if (!field->is_string())
      return reply_error(p, error_kind::invalid_argument, "level: must be a level name", re);
    auto stem = level::level_name_of(field->get_string());
    if (!stem) return reply_error(p, error_kind::invalid_argument, "level: " + stem.message(), re);
    file = root / (*stem + std::string(level::level_file_extension));
    doc.name = *stem;
  } else if (level_file_) {
    file = *level_file_;
  } else {
    return reply_error(p, error_kind::invalid_argument,
                       "level: required: this level came from an OBJ and has no level file yet", re);
  }
  // Resolved at every save: the file (or a new name) may be a symlink leading out.
  auto resolved = level::resolve_under_root(root, root, file.lexically_relative(root).generic_string());
  if (!resolved) return reply_error(p, error_kind::invalid_argument, "level: " + resolved.message(), re);
  file = *resolved;
  // A save as (a plain save writes the session's own file, which may be gone).
  if (field && !field->is_null())
    if (auto refused = overwrite_refusal(op, file, doc.name))
      return reply_error(p, error_kind::exists, *refused, re);
  // The session's paths are relative to the levels folder; the file's are
  // relative to the file (the same unless it lies in a subfolder).
  level::level_doc on_disk = doc;
  level::rebase_asset_paths(on_disk, root, file.parent_path());
  auto written = level::write_level_file(file, on_disk);
  if (!written) {
    spdlog::error("session {}: saving {} failed: {}", name_, file.string(), written.message());
    return reply_error(p, error_kind::internal, "save_level: " + written.message(), re);
  }
  const std::string saved = file.lexically_relative(root).generic_string();
  json::object out;
  out["op"] = "save_level";
  out["level"] = file.stem().string();
  out["file"] = saved;
  // The level's name after the save (a save as names it after its file):
  // the journal's replay and a replica take it from here.
  out["name"] = doc.name;
  // The file is written either way; only what the session calls its level
  // and where it saves next wait for the journal.
  if (!journal(p, out, re)) return;
  level_ = std::move(doc);
  saved_ = level_;
  level_file_ = file;
  ++op_seq_;
  spdlog::info("session {}: {} saved the level as {}", name_, p.id, saved);
  note_op(p.id, out);
  broadcast_applied(p.id, std::move(out), re);
}

}  // namespace roomcast::server
