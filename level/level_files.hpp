#pragma once

#include <cstdint>
#include <filesystem>
#include <string_view>

#include "common/result.hpp"
#include "level/level.hpp"
#include "level/level_reader.hpp"
#include "level/names.hpp"

namespace roomcast::level {

// Resolves `relative` (a path from a document) against base_dir and refuses it
// unless it stays under root, both lexically and once symlinks are resolved.
// base_dir must be under root; a relative base_dir is taken relative to root.
// Refuses empty paths, absolute paths, NUL bytes and overlong names (a
// component over 255 bytes, or over 4096 in all). Messages start with the
// quoted path so a caller can put the field in front:
// `"../x.obj" leaves the levels folder`. Returns the resolved path.
result<std::filesystem::path> resolve_under_root(const std::filesystem::path& root,
                                                 const std::filesystem::path& base_dir,
                                                 std::string_view relative);

// Where the level a user names lies under root, for load_level, --level and
// POST /api/sessions alike: a level name ("lab" or "lab.json", the rule of
// level_name_of, as GET /api/levels lists them) is the file root/lab.json; a
// path ending in ".obj", ".glb" or ".gltf" in any case (names_obj_level) is a model to open as a
// bare level, checked like any asset path. Either is then checked with
// resolve_under_root, so a symlink out is refused. Messages start with the
// quoted name: `"my level" is not a level name (...)`, `"../x.obj" leaves the
// levels folder`. Whether the file exists is not checked here.
struct level_location {
  std::filesystem::path file;
  bool bare_obj = false;
};
result<level_location> resolve_level(const std::filesystem::path& root, std::string_view name);

// Rewrites every model asset, model texture and sprite texture of `level`, written relative
// to from_dir, as the same file relative to to_dir. Lexical: both folders lie
// under one root and the paths were checked with resolve_under_root.
void rebase_asset_paths(level_doc& level, const std::filesystem::path& from_dir,
                        const std::filesystem::path& to_dir);

// Reads and parses a level file that must be under root (a relative `file` is
// taken relative to root) and at most max_bytes long, then checks every model
// asset, model texture and sprite texture with resolve_under_root against the file's folder.
// Paths in the document stay as written. Messages name the file relative to
// root: "sub/a.json: models[3].asset: \"../../x\" leaves the levels folder".
// Whether asset files exist is not checked here.
result<parsed_level> read_level_file(const std::filesystem::path& file, const std::filesystem::path& root,
                                     std::uint64_t max_bytes = 16 << 20);

// Writes serialize_level(level) to `file` atomically: a temporary file in the
// same folder, fsync, rename over. A previous version is kept beside it as
// "<file name>.bak" (e.g. "default.json.bak"), replacing an older .bak.
result<bool> write_level_file(const std::filesystem::path& file, const level_doc& level);

}  // namespace roomcast::level
