#include "renderer/gltf_mesh.hpp"

#include <cmath>
#include <cstring>
#include <limits>
#include <vector>

#include <glm/geometric.hpp>
#include <glm/mat3x3.hpp>
#include <glm/matrix.hpp>
#include <glm/vec4.hpp>

namespace roomcast::render::gltf {
namespace {

int component_bytes(int type) {
  switch (type) {
    case TINYGLTF_COMPONENT_TYPE_BYTE:
    case TINYGLTF_COMPONENT_TYPE_UNSIGNED_BYTE:
      return 1;
    case TINYGLTF_COMPONENT_TYPE_SHORT:
    case TINYGLTF_COMPONENT_TYPE_UNSIGNED_SHORT:
      return 2;
    case TINYGLTF_COMPONENT_TYPE_INT:
    case TINYGLTF_COMPONENT_TYPE_UNSIGNED_INT:
    case TINYGLTF_COMPONENT_TYPE_FLOAT:
      return 4;
    default:
      return 0;
  }
}

int type_components(int type) {
  switch (type) {
    case TINYGLTF_TYPE_SCALAR:
      return 1;
    case TINYGLTF_TYPE_VEC2:
      return 2;
    case TINYGLTF_TYPE_VEC3:
      return 3;
    case TINYGLTF_TYPE_VEC4:
      return 4;
    default:
      return 0;  // matrices are no vertex attribute the renderer reads
  }
}

// Component c of element i, as a float; memcpy since glTF data need not be aligned.
float component(const accessor_data& a, std::size_t i, int c) {
  const unsigned char* p =
      a.base + i * a.stride + std::size_t(c) * std::size_t(component_bytes(a.component_type));
  switch (a.component_type) {
    case TINYGLTF_COMPONENT_TYPE_FLOAT: {
      float f;
      std::memcpy(&f, p, 4);
      return f;
    }
    case TINYGLTF_COMPONENT_TYPE_UNSIGNED_BYTE:
      return a.normalized ? float(p[0]) / 255.0f : float(p[0]);
    case TINYGLTF_COMPONENT_TYPE_UNSIGNED_SHORT: {
      std::uint16_t v;
      std::memcpy(&v, p, 2);
      return a.normalized ? float(v) / 65535.0f : float(v);
    }
    default:
      return 0.0f;
  }
}

std::uint32_t index_at(const accessor_data& a, std::size_t i) {
  const unsigned char* p = a.base + i * a.stride;
  if (a.component_type == TINYGLTF_COMPONENT_TYPE_UNSIGNED_BYTE) return p[0];
  if (a.component_type == TINYGLTF_COMPONENT_TYPE_UNSIGNED_SHORT) {
    std::uint16_t v;
    std::memcpy(&v, p, 2);
    return v;
  }
  std::uint32_t v;
  std::memcpy(&v, p, 4);
  return v;
}

// Normalised in double, as the OBJ loader does; zero or non-finite gives zero.
glm::vec3 unit_or_zero(const glm::dvec3& v) {
  const double length = std::sqrt(glm::dot(v, v));
  if (!(length > 0.0) || !std::isfinite(length)) return glm::vec3(0.0f);
  return glm::vec3(v * (1.0 / length));
}

// An attribute's accessor with the shape it must have, or an error naming it.
result<accessor_data> attribute(const tinygltf::Model& model, const tinygltf::Primitive& p, const char* name,
                                int components, bool may_be_normalized_int, const std::string& prefix) {
  const std::string what = prefix + ": " + name;
  auto a = read_accessor(model, p.attributes.at(name), what);
  if (!a) return a;
  const bool int_ok = may_be_normalized_int && a->normalized &&
                      (a->component_type == TINYGLTF_COMPONENT_TYPE_UNSIGNED_BYTE ||
                       a->component_type == TINYGLTF_COMPONENT_TYPE_UNSIGNED_SHORT);
  if (a->components != components || (a->component_type != TINYGLTF_COMPONENT_TYPE_FLOAT && !int_ok))
    return error{what + " has a component type or element type glTF does not allow for it"};
  return a;
}

// The primitive's triangles as vertex indices local to it (0..count-1).
result<std::vector<std::uint32_t>> corner_indices(const tinygltf::Model& model, const tinygltf::Primitive& p,
                                                  std::size_t vertex_count, const std::string& prefix) {
  std::vector<std::uint32_t> out;
  if (p.indices < 0) {
    out.resize(vertex_count);
    for (std::size_t i = 0; i < vertex_count; ++i) out[i] = std::uint32_t(i);
    return out;
  }
  auto a = read_accessor(model, p.indices, prefix + ": the indices");
  if (!a) return a.err();
  if (a->components != 1 || (a->component_type != TINYGLTF_COMPONENT_TYPE_UNSIGNED_BYTE &&
                             a->component_type != TINYGLTF_COMPONENT_TYPE_UNSIGNED_SHORT &&
                             a->component_type != TINYGLTF_COMPONENT_TYPE_UNSIGNED_INT))
    return error{prefix + ": the indices are not unsigned 8, 16 or 32-bit scalars"};
  out.resize(a->count);
  for (std::size_t i = 0; i < a->count; ++i) out[i] = index_at(*a, i);
  return out;
}

// Each vertex's normal: NORMAL placed by the inverse transpose of `world`,
// or, without it, docs/rendering.md's rule for an OBJ without `vn`, a vertex
// of the primitive standing for a position index, over the kept triangles as placed.
result<std::vector<glm::vec3>> vertex_normals(const tinygltf::Model& model, const tinygltf::Primitive& p,
                                              const glm::dmat4& world, const std::vector<glm::dvec3>& placed,
                                              const std::vector<std::uint32_t>& kept,
                                              const std::string& prefix) {
  const std::size_t n = placed.size();
  std::vector<glm::vec3> normals(n);
  if (p.attributes.count("NORMAL")) {
    auto given = attribute(model, p, "NORMAL", 3, false, prefix);
    if (!given) return given.err();
    if (given->count != n) return error{prefix + ": NORMAL has a count other than POSITION's"};
    const glm::dmat3 normal_matrix = glm::transpose(glm::inverse(glm::dmat3(world)));
    for (std::size_t i = 0; i < n; ++i)
      normals[i] = unit_or_zero(normal_matrix * glm::dvec3(component(*given, i, 0), component(*given, i, 1),
                                                           component(*given, i, 2)));
  } else {
    std::vector<glm::dvec3> sums(n, glm::dvec3(0.0));
    for (std::size_t t = 0; t < kept.size(); t += 3) {
      const glm::dvec3 &a = placed[kept[t]], &b = placed[kept[t + 1]], &c = placed[kept[t + 2]];
      const glm::dvec3 face = glm::cross(b - a, c - a);
      for (int k = 0; k < 3; ++k) sums[kept[t + std::size_t(k)]] += face;
    }
    for (std::size_t i = 0; i < n; ++i) normals[i] = unit_or_zero(sums[i]);
  }

  return normals;
}

}  // namespace

result<accessor_data> read_accessor(const tinygltf::Model& model, int index, const std::string& what) {
  if (index < 0 || std::size_t(index) >= model.accessors.size())
    return error{what + ": accessor " + std::to_string(index) + " does not exist"};
  const tinygltf::Accessor& acc = model.accessors[std::size_t(index)];
  if (acc.sparse.isSparse) return error{what + ": sparse accessors are not supported"};
  if (acc.bufferView < 0 || std::size_t(acc.bufferView) >= model.bufferViews.size())
    return error{what + ": accessor " + std::to_string(index) + " has no buffer view"};
  const tinygltf::BufferView& view = model.bufferViews[std::size_t(acc.bufferView)];
  if (view.buffer < 0 || std::size_t(view.buffer) >= model.buffers.size())
    return error{what + ": buffer view " + std::to_string(acc.bufferView) + " names no buffer"};
  const std::size_t buffer_size = model.buffers[std::size_t(view.buffer)].data.size();
  accessor_data a;
  a.component_type = acc.componentType;
  a.components = type_components(acc.type);
  a.normalized = acc.normalized;
  a.count = acc.count;
  const std::size_t element = std::size_t(component_bytes(acc.componentType)) * std::size_t(a.components);
  a.stride = view.byteStride != 0 ? view.byteStride : element;
  const auto outside = [&] {
    return error{what + ": accessor " + std::to_string(index) + " lies outside its buffer"};
  };
  if (element == 0) return error{what + ": accessor " + std::to_string(index) + " has an unknown type"};
  if (a.stride < element)
    return error{what + ": accessor " + std::to_string(index) + "'s stride is below its element size"};
  if (view.byteOffset > buffer_size || view.byteLength > buffer_size - view.byteOffset) return outside();
  if (a.count > 0) {
    // Each step is checked before it is multiplied, so no sum wraps.
    if (acc.byteOffset > view.byteLength || element > view.byteLength - acc.byteOffset) return outside();
    const std::size_t room = view.byteLength - acc.byteOffset - element;
    if ((a.count - 1) > room / a.stride) return outside();
  }
  a.base = model.buffers[std::size_t(view.buffer)].data.data() + view.byteOffset + acc.byteOffset;
  return a;
}

std::optional<error> add_primitive(const tinygltf::Model& model, const tinygltf::Primitive& p,
                                   const glm::dmat4& world, std::uint32_t material, bool with_uvs,
                                   const std::string& prefix, mesh& m, primitive_counts& counts) {
  if (!p.attributes.count("POSITION")) return error{prefix + " has no POSITION"};
  auto positions = attribute(model, p, "POSITION", 3, false, prefix);
  if (!positions) return positions.err();
  const std::size_t n = positions->count;
  const std::size_t first = m.positions.size();
  if (n > std::numeric_limits<std::uint32_t>::max() - first) return error{prefix + " has too many vertices"};
  std::vector<glm::dvec3> placed(n);
  for (std::size_t i = 0; i < n; ++i) {
    const glm::dvec4 local(component(*positions, i, 0), component(*positions, i, 1),
                           component(*positions, i, 2), 1.0);
    placed[i] = glm::dvec3(world * local);
    if (!std::isfinite(placed[i].x) || !std::isfinite(placed[i].y) || !std::isfinite(placed[i].z))
      return error{prefix + ": vertex " + std::to_string(i) + " has a position that is not a finite number"};
  }
  auto corners = corner_indices(model, p, n, prefix);
  if (!corners) return corners.err();
  counts.left_over_indices += corners->size() % 3;
  // A mirroring transform turns counter-clockwise triangles clockwise; glTF
  // says to swap them back, so front faces stay front faces.
  const bool mirrored = glm::determinant(glm::dmat3(world)) < 0.0;
  std::vector<std::uint32_t> kept;
  kept.reserve(corners->size());
  for (std::size_t t = 0; t + 2 < corners->size(); t += 3) {
    std::uint32_t v[3] = {(*corners)[t], (*corners)[t + 1], (*corners)[t + 2]};
    if (v[0] >= n || v[1] >= n || v[2] >= n) {
      ++counts.bad_triangles;
      continue;
    }
    if (mirrored) std::swap(v[1], v[2]);
    kept.insert(kept.end(), {v[0], v[1], v[2]});
  }

  auto normals = vertex_normals(model, p, world, placed, kept, prefix);
  if (!normals) return normals.err();
  const bool has_uv = p.attributes.count("TEXCOORD_0") > 0;
  std::vector<glm::vec2> uvs(with_uvs ? n : 0, glm::vec2(0.0f));
  if (with_uvs && has_uv) {
    auto given = attribute(model, p, "TEXCOORD_0", 2, true, prefix);
    if (!given) return given.err();
    if (given->count != n) return error{prefix + ": TEXCOORD_0 has a count other than POSITION's"};
    for (std::size_t i = 0; i < n; ++i) uvs[i] = {component(*given, i, 0), 1.0f - component(*given, i, 1)};
  }

  for (std::size_t i = 0; i < n; ++i) {
    m.positions.emplace_back(placed[i]);
    m.bounds.add(m.positions.back());
    m.normals.push_back((*normals)[i]);
  }
  if (with_uvs) m.uvs.insert(m.uvs.end(), uvs.begin(), uvs.end());
  for (std::uint32_t v : kept) m.indices.push_back(std::uint32_t(first) + v);
  m.triangle_material.insert(m.triangle_material.end(), kept.size() / 3, material);
  if (with_uvs) m.triangle_has_uv.insert(m.triangle_has_uv.end(), kept.size() / 3, has_uv ? 1 : 0);
  return std::nullopt;
}

}  // namespace roomcast::render::gltf
