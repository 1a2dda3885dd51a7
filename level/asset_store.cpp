#include "level/asset_store.hpp"

#include <utility>

#include "level/level_files.hpp"
#include "level/names.hpp"
#include "renderer/gltf_loader.hpp"

namespace roomcast::level {

namespace {
std::filesystem::path canonical_or_self(const std::filesystem::path& p) {
  std::error_code ec;
  auto c = std::filesystem::weakly_canonical(p, ec);
  return ec ? p : c;
}
}  // namespace

asset_store::asset_store(std::filesystem::path root, render::obj_limits obj_limits,
                         render::image_limits image_limits)
    : root_(canonical_or_self(root)), obj_limits_(std::move(obj_limits)), image_limits_(image_limits) {
  // A model's textures, as every asset, must lie under the levels root.
  if (obj_limits_.texture_root.empty()) obj_limits_.texture_root = root_;
}

// One file loaded once and kept in `cache`. Loading happens outside the lock:
// a big file must not stall other users. Threads that loaded the same file at
// once keep the first asset stored, and only its load's warnings: the user
// hears of each file's problems once. A failed load is not kept.
template <class Asset, class Load>
result<std::shared_ptr<const Asset>> asset_store::load_once(
    std::map<std::filesystem::path, std::shared_ptr<const Asset>>& cache, const std::filesystem::path& file,
    Load load) {
  const auto key = canonical_or_self(file);
  {
    std::lock_guard lock(mutex_);
    if (auto it = cache.find(key); it != cache.end()) return it->second;
  }
  std::vector<std::string> warnings;
  result<std::shared_ptr<const Asset>> loaded = load(key, warnings);
  if (!loaded) return error{relative(loaded.message())};
  std::lock_guard lock(mutex_);
  auto [it, inserted] = cache.emplace(key, std::move(*loaded));
  if (inserted)
    for (auto& w : warnings) warnings_.push_back(relative(std::move(w)));
  return it->second;
}

result<std::shared_ptr<const render::mesh>> asset_store::mesh(const std::filesystem::path& file) {
  return load_once(meshes_, file,
                   [&](const std::filesystem::path& key,
                       std::vector<std::string>& warnings) -> result<std::shared_ptr<const render::mesh>> {
                     auto loaded = render::load_model(key, obj_limits_);
                     if (!loaded) return loaded.err();
                     warnings = std::move(loaded->warnings);
                     return std::move(loaded->mesh);
                   });
}

result<std::shared_ptr<const render::image>> asset_store::texture(const std::filesystem::path& file) {
  return load_once(textures_, file,
                   [&](const std::filesystem::path& key,
                       std::vector<std::string>&) -> result<std::shared_ptr<const render::image>> {
                     auto loaded = render::read_png(key, image_limits_);
                     if (!loaded) return loaded.err();
                     return std::make_shared<const render::image>(std::move(loaded).value());
                   });
}

result<std::shared_ptr<const render::texture>> asset_store::model_texture(const std::filesystem::path& file) {
  const render::image_limits limits{obj_limits_.max_texture_file_bytes, obj_limits_.max_texture_pixels};
  return load_once(model_textures_, file,
                   [&](const std::filesystem::path& key,
                       std::vector<std::string>&) -> result<std::shared_ptr<const render::texture>> {
                     auto loaded = render::read_image(key, limits);
                     if (!loaded && !obj_limits_.max_texture_pixels_name.empty() &&
                         loaded.message().find("more than the limit") != std::string::npos)
                       return error{loaded.message() + " (" + obj_limits_.max_texture_pixels_name + ")"};
                     if (!loaded) return loaded.err();
                     if (loaded->width <= 0 || loaded->height <= 0)
                       return error{key.string() + ": the image is empty"};
                     return std::make_shared<const render::texture>(render::make_texture(*loaded));
                   });
}

template <class Asset, class Get>
asset_store::named_asset<Asset> asset_store::named(const std::filesystem::path& level_dir,
                                                   std::string_view name, Get get) {
  auto path = resolve_under_root(root_, level_dir, name);
  if (!path) return {nullptr, true, path.message()};
  auto loaded = (this->*get)(*path);
  if (!loaded) return {nullptr, false, loaded.message()};
  return {std::move(*loaded), false, {}};
}

asset_store::named_asset<render::mesh> asset_store::level_mesh(const std::filesystem::path& level_dir,
                                                               std::string_view name) {
  return named<render::mesh>(level_dir, name, &asset_store::mesh);
}

asset_store::named_asset<render::image> asset_store::level_texture(const std::filesystem::path& level_dir,
                                                                   std::string_view name) {
  return named<render::image>(level_dir, name, &asset_store::texture);
}

asset_store::named_asset<render::texture> asset_store::level_model_texture(
    const std::filesystem::path& level_dir, std::string_view name) {
  return named<render::texture>(level_dir, name, &asset_store::model_texture);
}

// The loaders name files by the paths they were given, which are absolute:
// messages go to clients, who know files by their place under the root.
std::string asset_store::relative(std::string message) const {
  const std::string prefix = root_.string() + "/";
  for (std::size_t at = message.find(prefix); at != std::string::npos; at = message.find(prefix, at))
    message.erase(at, prefix.size());
  return message;
}

void asset_store::forget(const std::filesystem::path& file) {
  const auto key = canonical_or_self(file);
  std::lock_guard lock(mutex_);
  textures_.erase(key);
  model_textures_.erase(key);
  if (asset_kind_of(key.filename().string()) == asset_kind::model)
    meshes_.erase(key);
  else
    meshes_.clear();
}

std::vector<std::string> asset_store::take_warnings() {
  std::lock_guard lock(mutex_);
  return std::exchange(warnings_, {});
}

}  // namespace roomcast::level
