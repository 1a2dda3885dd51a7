#pragma once

#include <cstddef>
#include <cstdint>
#include <optional>
#include <string>

#include <tiny_gltf.h>
#include <glm/mat4x4.hpp>

#include "common/result.hpp"
#include "renderer/mesh.hpp"

namespace roomcast::render::gltf {

// The glTF loader's geometry step (renderer/gltf_loader.cpp reads the file
// and walks the nodes): reading accessors, checked against their buffers,
// and adding one primitive, as placed by its node, to the mesh.

// One accessor's elements, checked to lie inside its buffer view and buffer.
struct accessor_data {
  const unsigned char* base = nullptr;  // element 0
  std::size_t stride = 0;
  std::size_t count = 0;
  int component_type = 0;
  int components = 0;  // 1 (SCALAR), 2 (VEC2), 3 (VEC3), ...
  bool normalized = false;
};
// `what` names the accessor's use in messages ("m.glb: primitive 0 of mesh 0: POSITION").
result<accessor_data> read_accessor(const tinygltf::Model& model, int index, const std::string& what);

// What add_primitive left out, for the loader's one warning of each kind.
struct primitive_counts {
  std::size_t bad_triangles = 0;      // an index past the primitive's vertices
  std::size_t left_over_indices = 0;  // a count not a multiple of 3
};

// Appends primitive `p` to `m`, its positions and normals placed by `world`
// (normals by its inverse transpose; a mirroring matrix turns the winding
// back), its vertices after those already there, its triangles with material
// `material` (an index into m.materials) and, when `with_uvs`, TEXCOORD_0 as
// (u, 1 - v) since glTF's v runs down the image. Grows m.bounds by every
// vertex it adds. Errors (a missing POSITION, an accessor out of its buffer,
// a component type the attribute may not have, a non-finite position) name
// the primitive through `prefix`.
std::optional<error> add_primitive(const tinygltf::Model& model, const tinygltf::Primitive& p,
                                   const glm::dmat4& world, std::uint32_t material, bool with_uvs,
                                   const std::string& prefix, mesh& m, primitive_counts& counts);

}  // namespace roomcast::render::gltf
