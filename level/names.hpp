#pragma once

#include <cstddef>
#include <optional>
#include <string>
#include <string_view>

#include "common/result.hpp"

namespace roomcast::level {

// The rules for the names users give the server, one for each kind of name,
// used by every entry point that takes one:
// - level names: load_level, save_level, --level and POST /api/sessions take
//   exactly the names GET /api/levels lists (list_levels lists only files
//   whose names pass); the page checks the same rule (web/js/editor/levels.js
//   LEVEL_NAME: keep the two in step);
// - session names: --session, POST /api/sessions and the session folders the
//   server recovers;
// - upload names: POST /api/assets, with the extensions GET /api/assets lists.
// Messages start with the quoted name, as resolve_under_root's do, so that a
// caller puts the field in front: `level: "a b" is not a level name (...)`.

// A level is a file NAME.json directly in the levels folder, NAME being 1..64
// of A-Z a-z 0-9 _ - (no '.', no folders: so no hidden files, backups or
// temporaries either).
inline constexpr std::size_t max_level_name_bytes = 64;
inline constexpr std::string_view level_file_extension = ".json";
bool is_level_name(std::string_view name);

// The level `given` names: "lab" or "lab.json" (as GET /api/levels shows the
// name and the file) is the level "lab". Anything else is refused with the
// rule in the message.
result<std::string> level_name_of(std::string_view given);

// Whether `given` names a model to open as a bare level instead: a path ending
// in ".obj", ".glb" or ".gltf" in any case, checked like any asset path (resolve_under_root), as
// GET /api/assets lists the models.
bool names_obj_level(std::string_view given);

// A session name: 1..64 of A-Z a-z 0-9 _ -; it is also the name of the
// session's folder in the state folder.
inline constexpr std::size_t max_session_name_bytes = 64;
bool is_session_name(std::string_view name);
// Why `name` is not a session name; none when it is one.
std::optional<std::string> check_session_name(std::string_view name);

// What an asset file is, by its extension in any case: the one table behind
// the asset listing and the upload check.
// .obj/.glb/.gltf, .mtl, .png/.jpg/.jpeg, .bin (a glTF's buffer)
enum class asset_kind { other, model, material, texture, buffer };
asset_kind asset_kind_of(std::string_view file_name);

// An upload name: a plain file name, 1..100 of A-Z a-z 0-9 . _ -, not
// starting with '.', of a model, material or texture (asset_kind_of, so
// "X.OBJ" is a model as the listing shows it). Why not; none when it is one.
inline constexpr std::size_t max_upload_name_bytes = 100;
std::optional<std::string> check_upload_name(std::string_view name);

}  // namespace roomcast::level
