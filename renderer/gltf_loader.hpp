#pragma once

#include <filesystem>
#include <string>
#include <string_view>

#include "common/result.hpp"
#include "renderer/obj_loader.hpp"

namespace roomcast::render {

// Whether a file name ends in .glb or .gltf (any case): the models load_gltf reads.
bool is_gltf_name(const std::filesystem::path& path);

// Loads a glTF 2.0 file, binary (.glb) or JSON (.gltf, with its buffers and
// images in files beside it or in data: URIs), the way docs/rendering.md
// "glTF models" says: every triangle primitive of the default scene's nodes
// with the node transforms baked in, NORMAL where present (else the OBJ
// rule's computed normals), TEXCOORD_0, and each material's baseColorFactor
// and baseColorTexture as the mesh's Kd and texture. OBJ's limits apply: the
// file and its buffers together at most max_bytes, max_triangles, and the
// texture sizes; every file it names must lie inside texture_root (empty: the
// file's own folder). Compression (Draco, meshopt) and every other required
// extension, sparse accessors and primitives other than triangles are
// errors naming the feature; what is read but not drawn (metallic,
// roughness, emission, animations, ...) is one warning naming it all.
result<loaded_mesh> load_gltf(const std::filesystem::path& path, const obj_limits& limits = {});

// The same from memory (uploads are checked before they are stored): `name`
// names the file in messages and tells .glb from .gltf by its extension;
// `dir` is where external URIs are looked for (empty: a file that names one
// is refused).
result<loaded_mesh> load_gltf_from_memory(std::string_view bytes, const std::string& name,
                                          const std::filesystem::path& dir, const obj_limits& limits = {});

// load_gltf or load_obj, by the file's extension.
result<loaded_mesh> load_model(const std::filesystem::path& path, const obj_limits& limits = {});

}  // namespace roomcast::render
