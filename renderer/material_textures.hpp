#pragma once

#include <filesystem>
#include <string>
#include <vector>

#include <tiny_obj_loader.h>

#include "renderer/mesh.hpp"
#include "renderer/obj_loader.hpp"

namespace roomcast::render {

// The OBJ loader's texture step: each material's map_Kd (tinyobjloader's
// material i is the mesh's material i + 1), looked for as the MTL was
// (relative to the OBJ's folder, `mtl_dir`) and only inside the limits'
// texture root, read as PNG or JPEG with the limits' sizes and made a
// texture with its mip chain, into m.material_textures and the names into
// m.material_texture_names. What cannot be had is a warning (prefixed) and
// the material stays untextured.
void load_material_textures(const std::vector<tinyobj::material_t>& materials,
                            const std::filesystem::path& mtl_dir, const std::string& prefix,
                            const obj_limits& limits, mesh& m, std::vector<std::string>& warnings);

}  // namespace roomcast::render
