#pragma once

#include <filesystem>
#include <map>
#include <memory>
#include <mutex>
#include <string>
#include <string_view>
#include <vector>

#include "common/result.hpp"
#include "renderer/image.hpp"
#include "renderer/image_io.hpp"
#include "renderer/mesh.hpp"
#include "renderer/obj_loader.hpp"
#include "renderer/texture.hpp"

namespace roomcast::level {

// The meshes and textures loaded from under one levels root, each file loaded
// once and shared by every model, sprite and frame that uses it. Lives as
// long as the server (or one run of the render tool); safe to use from any thread.
class asset_store {
 public:
  explicit asset_store(std::filesystem::path root, render::obj_limits obj_limits = {},
                       render::image_limits image_limits = {});

  // The levels root, made canonical: every path handed out lies below it.
  const std::filesystem::path& root() const { return root_; }

  // `file` must already be resolved under the root (see resolve_under_root).
  // Errors and warnings name files relative to the root.
  result<std::shared_ptr<const render::mesh>> mesh(const std::filesystem::path& file);
  result<std::shared_ptr<const render::image>> texture(const std::filesystem::path& file);
  // An image made a model texture (PNG or JPEG, with its mip chain), with the
  // OBJ limits' texture sizes: a model's `texture` override.
  result<std::shared_ptr<const render::texture>> model_texture(const std::filesystem::path& file);

  // A mesh or texture as a level document names it: `name` is written
  // relative to `level_dir` (under the root), is resolved with
  // resolve_under_root and loaded as above. A name that may not be used
  // (absolute, leaving the root) is told from a file that does not load:
  // clients hear of the two with different codes.
  template <class Asset>
  struct named_asset {
    std::shared_ptr<const Asset> asset;  // null when it could not be had
    bool bad_name = false;
    std::string message;  // why not: starts with the quoted name, or names the file
  };
  named_asset<render::mesh> level_mesh(const std::filesystem::path& level_dir, std::string_view name);
  named_asset<render::image> level_texture(const std::filesystem::path& level_dir, std::string_view name);
  named_asset<render::texture> level_model_texture(const std::filesystem::path& level_dir,
                                                   std::string_view name);

  // Drops what was loaded from `file` (resolved under the root), so that the
  // next use reads it again: an upload replaced or deleted it. A file that is
  // no model (an image, an MTL, a glTF's buffer) may be part of any mesh, so
  // every mesh is dropped too. Frames in flight keep what they hold.
  void forget(const std::filesystem::path& file);

  // The loaders' warnings since the last call, each naming its file.
  std::vector<std::string> take_warnings();

  // `message` with every "<root>/" taken out, so it names files as clients know them.
  std::string relative(std::string message) const;

 private:
  template <class Asset, class Load>
  result<std::shared_ptr<const Asset>> load_once(
      std::map<std::filesystem::path, std::shared_ptr<const Asset>>& cache, const std::filesystem::path& file,
      Load load);
  template <class Asset, class Get>
  named_asset<Asset> named(const std::filesystem::path& level_dir, std::string_view name, Get get);

  std::filesystem::path root_;
  render::obj_limits obj_limits_;
  render::image_limits image_limits_;
  std::mutex mutex_;
  std::map<std::filesystem::path, std::shared_ptr<const render::mesh>> meshes_;
  std::map<std::filesystem::path, std::shared_ptr<const render::image>> textures_;
  std::map<std::filesystem::path, std::shared_ptr<const render::texture>> model_textures_;
  std::vector<std::string> warnings_;
};

}  // namespace roomcast::level
