#pragma once

#include <cstdint>
#include <filesystem>
#include <memory>
#include <string>
#include <vector>

#include "common/result.hpp"
#include "renderer/mesh.hpp"

namespace roomcast::render {

// Limits for untrusted OBJ files; passing one is an error that says which.
struct obj_limits {
  std::uint64_t max_bytes = 256ull << 20;
  std::uint64_t max_triangles = 8'000'000;
  // Where max_triangles comes from, added to its message ("the server's --max-asset-triangles").
  std::string max_triangles_name;
  // tinyobjloader ear-clips a polygon in time quadratic in its vertex count,
  // so one long `f` line could stall the loader for minutes; with this cap a
  // file's ear clipping costs at most ~2 ns x max_triangles x this (~4 s).
  std::uint64_t max_face_vertices = 256;

  // Model textures (MTL map_Kd): the largest image, in pixels, with the name
  // of the setting it comes from for its message; the largest file; and the
  // folder every texture must lie in (empty: the OBJ's own folder). A texture
  // over a limit, outside the folder or unreadable is a warning, and its
  // triangles are drawn untextured.
  std::uint64_t max_texture_pixels = 4096ull * 4096ull;
  std::string max_texture_pixels_name;
  std::uint64_t max_texture_file_bytes = 32ull << 20;
  std::filesystem::path texture_root;
};

struct loaded_mesh {
  // Qualified: an unqualified `mesh` here would change meaning (the member).
  std::shared_ptr<const render::mesh> mesh;
  std::vector<std::string> warnings;  // each names the file (and line where known)
};

// Loads an OBJ (and the MTL files it names, from its folder) the way
// docs/rendering.md says: tinyobjloader with triangulation, `vn` where present,
// area-weighted normals otherwise, Kd per triangle, `vt` and each material's
// map_Kd texture (PNG or JPEG, decoded once, with its mip chain). A file that cannot be used
// is an error naming the file and, where there is one, the line.
result<loaded_mesh> load_obj(const std::filesystem::path& path, const obj_limits& limits = {});

// The same from memory (uploads are checked before they are stored).
// `name` is used in messages; `mtl_dir` is where MTL files are looked for
// (empty: materials are not loaded, with a warning per missing library).
result<loaded_mesh> load_obj_from_string(const std::string& obj_text, const std::string& name,
                                         const std::filesystem::path& mtl_dir, const obj_limits& limits = {});

}  // namespace roomcast::render
