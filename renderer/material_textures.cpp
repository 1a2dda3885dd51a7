#include "renderer/material_textures.hpp"

#include <map>
#include <memory>
#include <system_error>

#include "common/paths.hpp"
#include "renderer/image_io.hpp"
#include "renderer/texture.hpp"

namespace roomcast::render {

// Decoded once per call: several materials naming one file share it.
void load_material_textures(const std::vector<tinyobj::material_t>& materials,
                            const std::filesystem::path& mtl_dir, const std::string& prefix,
                            const obj_limits& limits, mesh& m, std::vector<std::string>& warnings) {
  std::map<std::filesystem::path, std::shared_ptr<const texture>> loaded;
  const std::filesystem::path root = limits.texture_root.empty() ? mtl_dir : limits.texture_root;
  const image_limits il{limits.max_texture_file_bytes, limits.max_texture_pixels};
  for (std::size_t i = 0; i < materials.size(); ++i) {
    const std::string& name = materials[i].diffuse_texname;
    m.material_texture_names[i + 1] = name;
    if (name.empty()) continue;
    const std::string what = prefix + "texture '" + name + "' of material '" + materials[i].name + "'";
    if (mtl_dir.empty()) {
      warnings.push_back(what + " not loaded: no folder to look for it in; drawn untextured");
      continue;
    }
    const std::filesystem::path path = mtl_dir / std::filesystem::path(name).relative_path();
    if (!common::resolves_within(root, path)) {
      warnings.push_back(what + " not loaded: it lies outside the levels folder; drawn untextured");
      continue;
    }
    std::error_code ec;
    const std::filesystem::path key = std::filesystem::weakly_canonical(path, ec);
    auto& slot = loaded[ec ? path : key];
    if (!slot) {
      auto img = read_image(path, il);
      if (!img) {
        std::string why = img.message();
        if (why.find("more than the limit") != std::string::npos && !limits.max_texture_pixels_name.empty())
          why += " (" + limits.max_texture_pixels_name + ")";
        warnings.push_back(what + " not loaded: " + why + "; drawn untextured");
        continue;
      }
      if (img->width <= 0 || img->height <= 0) {
        warnings.push_back(what + " not loaded: the image is empty; drawn untextured");
        continue;
      }
      slot = std::make_shared<const texture>(make_texture(*img));
    }
    m.material_textures[i + 1] = slot;
  }
}

}  // namespace roomcast::render
