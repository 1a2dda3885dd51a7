#include "level/session_level.hpp"

#include <system_error>
#include <utility>

#include "level/level_files.hpp"
#include "level/scene_builder.hpp"

namespace roomcast::level {

std::variant<level_location, open_failure> find_level(const std::filesystem::path& root,
                                                      const std::string& name) {
  auto where = resolve_level(root, name);
  if (!where) return open_failure{open_error::invalid_name, where.message()};
  std::error_code ec;
  if (!std::filesystem::is_regular_file(where->file, ec))
    return open_failure{open_error::not_found, "no level \"" + name + "\""};
  return std::move(*where);
}

open_result open_session_level(const std::filesystem::path& file, asset_store& assets,
                               std::optional<std::uint64_t> max_triangles) {
  auto opened = open_level(file, assets);
  if (!opened) return open_failure{open_error::invalid_level, opened.message()};
  rebase_asset_paths(opened->level, opened->level_dir, assets.root());
  const std::string subject = file.lexically_relative(assets.root()).generic_string();
  open_result out = open_session_level(std::move(opened->level), subject, assets, max_triangles);
  if (auto* ok = std::get_if<session_level>(&out))
    ok->warnings.insert(ok->warnings.begin(), opened->warnings.begin(), opened->warnings.end());
  return out;
}

open_result open_session_level(level_doc level, const std::string& subject, asset_store& assets,
                               std::optional<std::uint64_t> max_triangles) {
  auto built = build_scene(level, assets.root(), assets);
  if (!built) return open_failure{open_error::asset_error, subject + ": " + built.message()};
  if (max_triangles)
    if (auto over = over_level_triangles(built->scene, *max_triangles))
      return open_failure{open_error::too_large, subject + ": " + *over};
  if (auto over = over_level_textures(built->scene))
    return open_failure{open_error::too_large, subject + ": " + *over};
  return session_level{std::move(level), std::move(built->scene), std::move(built->warnings)};
}

}  // namespace roomcast::level
