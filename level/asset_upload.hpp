#pragma once

#include <cstdint>
#include <filesystem>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "level/names.hpp"
#include "renderer/obj_loader.hpp"

namespace roomcast::level {

// Storing a file a client uploads (POST /api/assets) under
// <levels>/assets/uploads/: the name is checked, the bytes are loaded the way
// the renderer would load them, and only a file that loads is written.

// The default of server_options::max_upload_bytes.
inline constexpr std::uint64_t default_max_upload_bytes = 16ull << 20;
// Where uploads go, relative to the levels root (and so to a level file there).
inline constexpr std::string_view uploads_folder = "assets/uploads";
// The name is checked with check_upload_name (level/names.hpp).

struct upload_outcome {
  // outside: the uploads folder or the file's name leads out of the levels
  // folder (a symlink), so nothing may be written there.
  // not_found: a replace or delete of a file that is not there.
  enum class status { stored, invalid_name, invalid_file, exists, not_found, outside, failed };
  status result = status::failed;
  std::string message;                // why, when not stored
  std::string asset;                  // "assets/uploads/<name>", when stored
  std::vector<std::string> warnings;  // the loader's, when stored
};

// Checks `name` and `bytes`, then writes the file atomically (a hidden
// temporary in the same folder, fsync, then a hard link to the final name so
// an existing file is never replaced, fsync of the folder). An existing file
// of that name is refused: the asset store keeps what it loaded by path, so a
// replaced file would not show until a restart. `root` is the levels folder;
// an OBJ is checked against `obj_limits` (the server's triangles per asset).
upload_outcome store_upload(const std::filesystem::path& root, std::string_view name,
                            const std::string& bytes, const render::obj_limits& obj_limits = {});

// The same check, then the bytes replace an uploaded file of that name in one
// step (a temporary renamed over it, fsync of the folder): a reader sees the
// old file or the new, never a part. A name with no file is not_found. The
// caller makes the asset store forget what it loaded from the file.
upload_outcome replace_upload(const std::filesystem::path& root, std::string_view name,
                              const std::string& bytes, const render::obj_limits& obj_limits = {});

// Removes an uploaded file (`asset` in the outcome names it); not_found when
// there is none. Whether a session uses it is the caller's to check first.
upload_outcome delete_upload(const std::filesystem::path& root, std::string_view name);

// The MTL check: text without NUL or other control bytes, every statement one
// tinyobjloader knows. Errors and warnings name the file and line.
std::optional<std::string> check_mtl_text(const std::string& text, const std::string& name,
                                          std::vector<std::string>& warnings);

}  // namespace roomcast::level
