#include "level/level_files.hpp"

#include <cerrno>
#include <limits>
#include <system_error>
#include <utility>

#include "common/durable_file.hpp"
#include "common/file_trace.hpp"
#include "common/files.hpp"
#include "common/paths.hpp"
#include "common/text.hpp"
#include "level/level_reader.hpp"
#include "level/level_writer.hpp"

namespace roomcast::level {

namespace fs = std::filesystem;

namespace {

constexpr std::size_t max_name_bytes = 255;
constexpr std::size_t max_path_bytes = 4096;

// The levels folder and a path in it (relative to it unless absolute), both
// with symlinks resolved; refused with `outside` unless the path lies in it.
struct resolved_in_root {
  fs::path root;
  fs::path path;
};
result<resolved_in_root> resolve_in_root(const fs::path& root, const fs::path& p,
                                         const std::string& outside) {
  std::error_code ec;
  resolved_in_root out;
  out.root = fs::canonical(root, ec);
  if (ec)
    return error{"the levels folder " + common::quote(root.string()) + " cannot be opened: " + ec.message()};
  out.path = fs::weakly_canonical(p.is_absolute() ? p : root / p, ec);
  if (ec || !common::is_within(out.root, out.path)) return error{outside};
  return out;
}

}  // namespace

result<fs::path> resolve_under_root(const fs::path& root, const fs::path& base_dir,
                                    std::string_view relative) {
  const std::string shown = common::quote(relative);
  if (relative.empty()) return error{shown + " is an empty path"};
  if (relative.find('\0') != std::string_view::npos) return error{shown + " contains a NUL byte"};
  if (relative.size() > max_path_bytes)
    return error{shown + " is longer than " + std::to_string(max_path_bytes) + " bytes"};
  const fs::path rel{std::string(relative)};
  if (rel.has_root_path()) return error{shown + " is an absolute path; paths are relative to the level"};
  for (const auto& part : rel) {
    if (part.native().size() > max_name_bytes)
      return error{shown + " has a name longer than " + std::to_string(max_name_bytes) + " bytes"};
  }

  auto in_root = resolve_in_root(
      root, base_dir, "the folder " + common::quote(base_dir.string()) + " is outside the levels folder");
  if (!in_root) return in_root.err();
  const fs::path& real_root = in_root->root;
  const fs::path& base = in_root->path;
  std::error_code ec;

  const std::string leaves = shown + " leaves the levels folder";
  // Lexically first, so ".." cannot climb out even through folders that do
  // not exist yet; then with symlinks resolved, so a link cannot lead out.
  const fs::path lexical = (base / rel).lexically_normal();
  if (!common::is_within(real_root, lexical)) return error{leaves};
  const fs::path real = fs::weakly_canonical(lexical, ec);
  if (ec) return error{shown + " cannot be resolved: " + ec.message()};
  if (!common::is_within(real_root, real)) return error{leaves};
  if (real.native().size() > max_path_bytes)
    return error{shown + " is longer than " + std::to_string(max_path_bytes) + " bytes once resolved"};
  return real;
}

result<level_location> resolve_level(const fs::path& root, std::string_view name) {
  level_location out;
  out.bare_obj = names_obj_level(name);
  std::string file(name);
  if (!out.bare_obj) {
    auto level = level_name_of(name);
    if (!level) return level.err();
    file = *level + std::string(level_file_extension);
  }
  auto path = resolve_under_root(root, root, file);
  if (!path) return path.err();
  out.file = std::move(*path);
  return out;
}

result<parsed_level> read_level_file(const fs::path& file, const fs::path& root, std::uint64_t max_bytes) {
  auto in_root = resolve_in_root(root, file, common::quote(file.string()) + " is outside the levels folder");
  if (!in_root) return in_root.err();
  const fs::path& real_root = in_root->root;
  const fs::path& real = in_root->path;
  std::error_code ec;
  // Messages name the file as the levels folder sees it, not the server's disk.
  const std::string name = real.lexically_relative(real_root).generic_string();

  const fs::file_status status = fs::status(real, ec);
  if (ec || !fs::exists(status)) return error{name + ": no such level file"};
  if (!fs::is_regular_file(status)) return error{name + ": not a regular file"};
  auto text = common::read_bounded(real, max_bytes);
  if (!text) return error{name + ": " + text.message()};

  auto parsed = parse_level(*text, name);
  if (!parsed) return parsed;
  const fs::path folder = real.parent_path();
  auto check = [&](const std::string& path, const std::string& relative) -> std::optional<error> {
    auto resolved = resolve_under_root(real_root, folder, relative);
    if (!resolved) return error{name + ": " + path + ": " + resolved.message()};
    return std::nullopt;
  };
  const level_doc& level = parsed->level;
  for (std::size_t i = 0; i < level.models.size(); ++i) {
    if (auto e = check("models[" + std::to_string(i) + "].asset", level.models[i].asset)) return *e;
    if (level.models[i].texture.empty()) continue;
    if (auto e = check("models[" + std::to_string(i) + "].texture", level.models[i].texture)) return *e;
  }
  for (std::size_t i = 0; i < level.sprites.size(); ++i) {
    if (auto e = check("sprites[" + std::to_string(i) + "].texture", level.sprites[i].texture)) return *e;
  }
  return parsed;
}

result<bool> write_level_file(const fs::path& file, const level_doc& level) {
  const std::string file_name = file.filename().string();
  if (file_name.empty() || file_name == "." || file_name == "..")
    return error{common::quote(file.string()) + " is not a file name"};
  const fs::path dir = file.has_parent_path() ? file.parent_path() : fs::path(".");

  auto written = common::write_temporary(dir, file_name, serialize_level(level));
  if (!written) return error{file.string() + ": " + written.message()};
  const fs::path tmp = *written;
  auto fail = [&](std::string message) {
    std::error_code ignored;
    fs::remove(tmp, ignored);
    return error{std::move(message)};
  };

  // Keep the previous version: copied (durably) to a temporary, then renamed
  // to .bak, so neither the file nor the .bak is ever half written.
  std::error_code ec;
  if (fs::is_regular_file(file, ec)) {
    auto previous = common::read_bounded(file, std::numeric_limits<std::uint64_t>::max());
    if (!previous) return fail(file.string() + ": the previous version: " + previous.message());
    auto bak_tmp = common::write_temporary(dir, file_name + ".bak", *previous);
    if (!bak_tmp) return fail(file.string() + ".bak: " + bak_tmp.message());
    common::traced_rename(*bak_tmp, dir / (file_name + ".bak"), ec);
    if (ec) {
      std::error_code ignored;
      fs::remove(*bak_tmp, ignored);
      return fail(file.string() + ".bak: cannot write: " + ec.message());
    }
  }
  common::traced_rename(tmp, file, ec);
  if (ec) return fail(file.string() + ": cannot replace: " + ec.message());
  // The renames live in the folder: flush it too.
  if (!common::sync_folder(dir))
    return error{dir.string() + ": cannot flush the folder: " + common::errno_text(errno)};
  return true;
}

void rebase_asset_paths(level_doc& level, const fs::path& from_dir, const fs::path& to_dir) {
  const fs::path from = from_dir.lexically_normal(), to = to_dir.lexically_normal();
  if (from == to) return;
  const auto rebase = [&](std::string& path) {
    path = (from / path).lexically_normal().lexically_relative(to).generic_string();
  };
  for (model_doc& m : level.models) {
    rebase(m.asset);
    if (!m.texture.empty()) rebase(m.texture);
  }
  for (sprite_doc& s : level.sprites) rebase(s.texture);
}

}  // namespace roomcast::level
