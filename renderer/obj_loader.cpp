#include "renderer/obj_loader.hpp"

#include <algorithm>
#include <cmath>
#include <cstddef>
#include <cstring>
#include <limits>
#include <map>
#include <optional>
#include <sstream>
#include <streambuf>
#include <unordered_map>
#include <utility>

#include <glm/geometric.hpp>
#include <glm/vec3.hpp>

// Declarations only (no TINYOBJLOADER_IMPLEMENTATION): the code is Debian's
// libtinyobjloader, the same build glref links, so both parse alike. The
// header compiles cleanly under -Wall -Wextra.
#include <tiny_obj_loader.h>

#include "common/files.hpp"
#include "common/paths.hpp"
#include "renderer/material_textures.hpp"

namespace roomcast::render {
namespace {

// Materials: mesh::materials holds materials[0] = (1,1,1) for "no material",
// then one entry per material tinyobjloader read, in its order, whether a face
// uses it or not (materials[i + 1] is tinyobjloader's material i). Keeping
// every entry makes the mapping a plain offset and the result independent of
// which faces were skipped.
constexpr std::uint32_t no_material = 0;

// A read-only stream buffer over memory the caller keeps alive, so that
// tinyobjloader can parse a large upload without a second copy of it.
// std::streambuf never writes into the get area (putback of a different
// character fails rather than storing), so the const_cast is safe.
class memory_buffer final : public std::streambuf {
 public:
  memory_buffer(const char* data, std::size_t size) {
    char* begin = const_cast<char*>(data);
    setg(begin, begin, begin + size);
  }
};

// Adds each line of tinyobjloader's message text to `out`, prefixed.
// tinyobjloader ends one of its warnings with "\n." ("Degenerated face
// found\n."); a line that is only "." is glued back onto the one before.
void add_lines(const std::string& text, const std::string& prefix, std::vector<std::string>& out) {
  std::istringstream lines(text);
  std::string line;
  bool previous_is_ours = false;
  while (std::getline(lines, line)) {
    while (!line.empty() && (line.back() == '\r' || line.back() == ' ')) line.pop_back();
    if (line.empty()) continue;
    if (line == "." && previous_is_ours) {
      out.back() += '.';
      continue;
    }
    out.push_back(prefix + line);
    previous_is_ours = true;
  }
}

std::string strip_trailing_newlines(std::string s) {
  while (!s.empty() && (s.back() == '\n' || s.back() == '\r')) s.pop_back();
  return s;
}

// A whole regular file of at most max_bytes, errors naming the file as given.
result<std::string> read_bounded(const std::filesystem::path& path, std::uint64_t max_bytes) {
  auto text = common::read_bounded(path, max_bytes);
  if (!text) return error{path.string() + ": " + text.message()};
  return text;
}

void warn_texture_options(const std::string& text, const std::string& prefix, std::vector<std::string>& out);

// Reads the MTL libraries an OBJ names (`mtllib`) from one folder, the way
// tinyobjloader's MaterialFileReader does (folder + "/" + name), with the
// same checks as the OBJ itself: regular files only, at most max_bytes.
// It exists because ObjReader::ParseFromString ignores the names in `mtllib`
// and MaterialFileReader would read /dev/zero, or split a folder at ':'.
// An empty folder means "do not load materials".
class mtl_folder_reader final : public tinyobj::MaterialReader {
 public:
  mtl_folder_reader(std::filesystem::path folder, std::uint64_t max_bytes)
      : folder_(std::move(folder)), max_bytes_(max_bytes) {}

  bool operator()(const std::string& mtl_name, std::vector<tinyobj::material_t>* materials,
                  std::map<std::string, int>* material_map, std::string* warn,
                  std::string* /*err: LoadMtl never fails, problems are warnings*/) override {
    if (folder_.empty()) {
      append(warn, "material library '" + mtl_name + "' not loaded: no folder to look for it in");
      return false;
    }
    // As tinyobjloader's JoinPath: a leading '/' does not escape the folder.
    const std::filesystem::path path = folder_ / std::filesystem::path(mtl_name).relative_path();
    // Nor does '..' or a symlink: an OBJ (an upload, say) may only name
    // material libraries in its own folder or below.
    if (!common::resolves_within(folder_, path)) {
      append(warn, "material library '" + mtl_name + "' not loaded: it lies outside the model's folder");
      return false;
    }
    auto text = read_bounded(path, max_bytes_);
    if (!text) {
      append(warn, "material library '" + mtl_name + "' not loaded: " + text.message());
      return false;
    }
    memory_buffer buffer(text->data(), text->size());
    std::istream in(&buffer);
    std::string mtl_warn;
    tinyobj::LoadMtl(material_map, materials, &in, &mtl_warn, nullptr);
    // LoadMtl's warnings do not say which library they are about.
    std::vector<std::string> lines;
    add_lines(mtl_warn, path.string() + ": ", lines);
    warn_texture_options(*text, path.string() + ": ", lines);
    for (const auto& line : lines) append(warn, line);
    return true;
  }

 private:
  static void append(std::string* warn, const std::string& line) {
    if (warn) *warn += line + "\n";
  }

  std::filesystem::path folder_;
  std::uint64_t max_bytes_;
};

bool is_blank(char c) {
  return c == ' ' || c == '\t';
}

// Calls fn(line_number, first, last) for each line of the text, from its
// first non-blank character to its end. Lines are split as tinyobjloader
// splits them ('\n', '\r' or "\r\n" end a line), so line numbers match its
// own messages.
template <class Fn>
void for_each_line(const char* data, std::size_t size, Fn fn) {
  std::size_t line = 0;
  const char* p = data;
  const char* const end = data + size;
  while (p < end) {
    ++line;
    const char* eol = p;
    while (eol < end && *eol != '\n' && *eol != '\r') ++eol;
    const char* q = p;
    while (q < eol && is_blank(*q)) ++q;
    if (!fn(line, q, eol)) return;
    p = eol;
    if (p < end) p += (*p == '\r' && p + 1 < end && p[1] == '\n') ? 2 : 1;
  }
}

// rendering.md: MTL texture options (`map_Kd -s 2 2 1 file.png`) are
// ignored, with a warning per line; tinyobjloader has already taken the file
// name from the end of the line.
void warn_texture_options(const std::string& text, const std::string& prefix, std::vector<std::string>& out) {
  for_each_line(text.data(), text.size(), [&](std::size_t line, const char* q, const char* eol) {
    static constexpr char keyword[] = "map_Kd";
    constexpr std::size_t n = sizeof keyword - 1;
    if (std::size_t(eol - q) <= n || std::memcmp(q, keyword, n) != 0 || !is_blank(q[n])) return true;
    for (const char* c = q + n; c + 1 < eol; ++c) {
      if (is_blank(c[0]) && c[1] == '-') {
        out.push_back(prefix + "line " + std::to_string(line) +
                      ": map_Kd options ignored (only the file name is used)");
        break;
      }
    }
    return true;
  });
}

// A `vw` (skin weight) line, as tinyobjloader recognises one.
bool is_skin_weight_line(const char* first, const char* last) {
  return last - first >= 3 && first[0] == 'v' && first[1] == 'w' && is_blank(first[2]);
}

// What a pass over the text finds before tinyobjloader sees it.
struct obj_scan {
  std::uint64_t triangles = 0;
  std::size_t skin_weight_lines = 0;
  std::size_t first_skin_weight_line = 0;
};

// Counts the triangles tinyobjloader's triangulation can make (k - 2 for a
// face of k vertices) before it runs, so that a file over the limits is
// refused before it is parsed, ear-clipped and held in memory, and counts the
// `vw` lines. Face vertices are split as tinyobjloader splits them (a NUL
// ends a line's text, vertices are separated by spaces and tabs).
result<obj_scan> scan_obj(const char* data, std::size_t size, const std::string& prefix,
                          const obj_limits& limits) {
  obj_scan scan;
  std::optional<error> failure;
  for_each_line(data, size, [&](std::size_t line, const char* q, const char* eol) {
    if (eol - q >= 2 && q[0] == 'f' && is_blank(q[1])) {
      std::uint64_t vertices = 0;
      bool in_token = false;
      for (const char* c = q + 2; c < eol && *c != '\0'; ++c) {
        const bool blank = is_blank(*c);
        if (!blank && !in_token) ++vertices;
        in_token = !blank;
      }
      if (vertices > limits.max_face_vertices) {
        failure = error{prefix + "line " + std::to_string(line) + ": a face of " + std::to_string(vertices) +
                        " vertices, over the limit of " + std::to_string(limits.max_face_vertices)};
        return false;
      }
      if (vertices >= 3) scan.triangles += vertices - 2;
    } else if (is_skin_weight_line(q, eol)) {
      if (scan.skin_weight_lines++ == 0) scan.first_skin_weight_line = line;
    }
    return true;
  });
  if (failure) return *failure;
  return scan;
}

std::string over_triangle_limit(const std::string& prefix, std::uint64_t count, std::uint64_t limit,
                                const std::string& limit_name) {
  return prefix + std::to_string(count) + " triangles, over the limit of " + std::to_string(limit) +
         " triangles" + (limit_name.empty() ? "" : " (" + limit_name + ")");
}

// One kept triangle, as tinyobjloader's indices.
struct triangle {
  int v[3];
  int n[3];  // -1: no usable `vn`, the computed normal is used
  int t[3];  // -1: no usable `vt`, (u, v) = (0, 0)
  std::uint32_t material;
};

glm::vec3 position_of(const tinyobj::attrib_t& at, int i) {
  const std::size_t k = 3 * static_cast<std::size_t>(i);
  return {at.vertices[k], at.vertices[k + 1], at.vertices[k + 2]};
}

// Normalised in double as glref does, so that both renderers light the same
// vertex the same way; a zero or non-finite sum becomes zero (ambient only).
glm::vec3 unit_or_zero(const glm::dvec3& v) {
  const double length = std::sqrt(glm::dot(v, v));
  if (!(length > 0.0) || !std::isfinite(length)) return glm::vec3(0.0f);
  return glm::vec3(v * (1.0 / length));
}

// The most triangles a mesh may have: the limit, and 32-bit vertex indices
// (three per triangle must fit).
std::uint64_t triangle_limit_of(const obj_limits& limits) {
  constexpr std::uint64_t index_cap = std::numeric_limits<std::uint32_t>::max() / 3;
  return std::min<std::uint64_t>(limits.max_triangles, index_cap);
}

// tinyobjloader converts a `vw` line's joint ids to int unchecked, which is
// undefined for one like 1e39. Skin weights mean nothing to a static mesh,
// so those lines become comments ('v' -> '#', line numbers unchanged) in a
// copy of the text kept in `copy`; returns the text to parse.
const char* comment_out_skin_weights(const char* data, std::size_t size, std::string& copy) {
  copy.assign(data, size);
  char* const text = copy.data();
  for_each_line(text, size, [&](std::size_t, const char* q, const char* eol) {
    if (is_skin_weight_line(q, eol)) text[q - text] = '#';
    return true;
  });
  return text;
}

// What tinyobjloader made of the text.
struct tiny_obj {
  tinyobj::attrib_t at;
  std::vector<tinyobj::shape_t> shapes;
  std::vector<tinyobj::material_t> materials;
  std::string warn, err;
};

// The call ObjReader::ParseFromFile makes with glref's configuration
// (triangulate = true, vertex_color = false), but from memory and with the
// MTL reader above.
result<tiny_obj> run_tinyobjloader(const char* data, std::size_t size, const std::string& prefix,
                                   const std::filesystem::path& mtl_dir, std::uint64_t max_bytes) {
  tiny_obj tiny;
  memory_buffer buffer(data, size);
  std::istream in(&buffer);
  mtl_folder_reader mtl_reader(mtl_dir, max_bytes);
  const bool parsed = tinyobj::LoadObj(&tiny.at, &tiny.shapes, &tiny.materials, &tiny.warn, &tiny.err, &in,
                                       &mtl_reader, /*triangulate=*/true, /*default_vcols_fallback=*/false);
  if (!parsed) {
    const std::string why = strip_trailing_newlines(tiny.err);
    return error{prefix + (why.empty() ? std::string("tinyobjloader could not read it") : why)};
  }
  return tiny;
}

// The warnings of the scan and of tinyobjloader, in that order.
std::vector<std::string> parse_warnings(const obj_scan& scan, const tiny_obj& tiny,
                                        const std::string& prefix) {
  std::vector<std::string> warnings;
  if (scan.skin_weight_lines > 0) {
    warnings.push_back(prefix + "line " + std::to_string(scan.first_skin_weight_line) + ": ignored " +
                       std::to_string(scan.skin_weight_lines) + " skin weight line(s) (vw)");
  }
  add_lines(tiny.warn, prefix, warnings);
  // Text in err after a successful parse was not fatal, so it is a warning.
  add_lines(tiny.err, prefix, warnings);
  return warnings;
}

// The number of faces tinyobjloader's triangulation made, checked against
// what the scan predicted and the limit; a file with none is an error.
result<std::size_t> count_triangulated(const tiny_obj& tiny, std::uint64_t predicted,
                                       std::uint64_t triangle_limit, const std::string& prefix,
                                       const obj_limits& limits, std::vector<std::string>& warnings) {
  std::size_t tiny_triangles = 0;
  for (const auto& shape : tiny.shapes) tiny_triangles += shape.mesh.num_face_vertices.size();
  // tinyobjloader's ear clipper gives up on some polygons (self-intersecting
  // ones, say) and drops what is left of them without a word; glref draws the
  // same triangles, but the user should hear of it.
  if (tiny_triangles < predicted) {
    warnings.push_back(prefix + "triangulation made " + std::to_string(tiny_triangles) +
                       " triangle(s) where the faces have " + std::to_string(predicted) +
                       "; tinyobjloader dropped polygons it could not split (self-intersecting ones, or "
                       "quads with an out-of-range index)");
  }
  if (tiny_triangles == 0) {
    std::string message = prefix + "no faces found (is this an OBJ file?)";
    // tinyobjloader drops some faces itself (a quad with a bad index, a face
    // of fewer than three vertices) and its warnings say why; an error result
    // carries no warnings, so the first few go into the message.
    constexpr std::size_t shown = 3;
    for (std::size_t i = 0; i < warnings.size() && i < shown; ++i)
      message += (i == 0 ? "; tinyobjloader: " : "; ") + warnings[i].substr(prefix.size());
    if (warnings.size() > shown) message += " (and " + std::to_string(warnings.size() - shown) + " more)";
    return error{std::move(message)};
  }
  // The count above is an upper bound; this guards the indexing below should
  // tinyobjloader ever make more triangles than it.
  if (tiny_triangles > triangle_limit)
    return error{over_triangle_limit(prefix, tiny_triangles, triangle_limit, limits.max_triangles_name)};
  return tiny_triangles;
}

// A position beyond float's range (1e39, say) would poison the pivot and
// every transform of the model: it is refused, naming the vertex.
std::optional<error> non_finite_vertex(const tinyobj::attrib_t& at, const std::string& prefix) {
  for (std::size_t i = 0; i < at.vertices.size(); ++i)
    if (!std::isfinite(at.vertices[i]))
      return error{prefix + "vertex " + std::to_string(i / 3 + 1) +
                   " has a coordinate that is not a finite number"};
  return std::nullopt;
}

// The triangles to keep, in file order, and how many of each kind were not.
struct kept_triangles {
  std::vector<triangle> tris;
  std::size_t bad_faces = 0, bad_normals = 0, non_triangles = 0;
};

// Face `f` of `sm`, whose indices start at `offset`, as a triangle; false
// when a vertex index is out of range. A bad normal index only counts.
bool read_face(const tinyobj::mesh_t& sm, std::size_t f, std::size_t offset, std::size_t nv, std::size_t nn,
               std::size_t nt, std::size_t material_count, triangle& t, std::size_t& bad_normals) {
  bool valid = true;
  for (int k = 0; k < 3; ++k) {
    const tinyobj::index_t& ix = sm.indices[offset + static_cast<std::size_t>(k)];
    // Relative indices past the start come out below -1 (or as -1).
    if (ix.vertex_index < 0 || static_cast<std::size_t>(ix.vertex_index) >= nv) valid = false;
    t.v[k] = ix.vertex_index;
    t.n[k] = -1;
    // An out-of-range `vt` is (0, 0), as in glref.
    t.t[k] =
        ix.texcoord_index >= 0 && static_cast<std::size_t>(ix.texcoord_index) < nt ? ix.texcoord_index : -1;
    if (ix.normal_index >= 0 && static_cast<std::size_t>(ix.normal_index) < nn) {
      t.n[k] = ix.normal_index;
    } else if (ix.normal_index != -1) {
      ++bad_normals;
    }
  }
  if (!valid) return false;
  const int id = f < sm.material_ids.size() ? sm.material_ids[f] : -1;
  t.material = (id >= 0 && static_cast<std::size_t>(id) < material_count) ? static_cast<std::uint32_t>(id) + 1
                                                                          : no_material;
  return true;
}

// Pass 1: the triangles to keep, in file order.
kept_triangles collect_triangles(const tiny_obj& tiny, std::size_t tiny_triangles) {
  kept_triangles kept;
  kept.tris.reserve(tiny_triangles);
  const std::size_t nv = tiny.at.vertices.size() / 3;
  const std::size_t nn = tiny.at.normals.size() / 3;
  const std::size_t nt = tiny.at.texcoords.size() / 2;
  for (const auto& shape : tiny.shapes) {
    const auto& sm = shape.mesh;
    std::size_t offset = 0;
    for (std::size_t f = 0; f < sm.num_face_vertices.size(); ++f) {
      const std::size_t fv = sm.num_face_vertices[f];
      // Triangulation should leave only triangles; never trust it with indexing.
      if (fv != 3 || offset + fv > sm.indices.size()) {
        ++kept.non_triangles;
        offset += fv;
        continue;
      }
      triangle t{};
      if (read_face(sm, f, offset, nv, nn, nt, tiny.materials.size(), t, kept.bad_normals))
        kept.tris.push_back(t);
      else
        ++kept.bad_faces;
      offset += fv;
    }
  }
  return kept;
}

// Warns of what collect_triangles left out; none kept is an error.
std::optional<error> report_left_out(const kept_triangles& kept, const std::string& prefix,
                                     std::vector<std::string>& warnings) {
  if (kept.bad_faces) {
    warnings.push_back(prefix + "skipped " + std::to_string(kept.bad_faces) +
                       " triangle(s) with an out-of-range vertex index");
  }
  if (kept.bad_normals) {
    warnings.push_back(prefix + "ignored " + std::to_string(kept.bad_normals) +
                       " out-of-range normal index(es); computed normals used there");
  }
  if (kept.non_triangles) {
    warnings.push_back(prefix + "skipped " + std::to_string(kept.non_triangles) +
                       " face(s) that were not triangles after triangulation");
  }
  if (!kept.tris.empty()) return std::nullopt;
  std::string why = std::to_string(kept.bad_faces) + " triangle(s) with an out-of-range vertex index";
  if (kept.non_triangles)
    why += ", " + std::to_string(kept.non_triangles) + " face(s) not triangles after triangulation";
  return error{prefix + "no usable faces: " + why};
}

// Pass 2: area-weighted normals per position index: the unnormalised cross
// products are summed in double, in file order, as glref sums them.
std::vector<glm::dvec3> normal_sums(const tinyobj::attrib_t& at, const std::vector<triangle>& tris) {
  std::vector<glm::dvec3> sums(at.vertices.size() / 3, glm::dvec3(0.0));
  for (const triangle& t : tris) {
    const glm::dvec3 a(position_of(at, t.v[0])), b(position_of(at, t.v[1])), c(position_of(at, t.v[2]));
    const glm::dvec3 n = glm::cross(b - a, c - a);
    for (int k = 0; k < 3; ++k) sums[static_cast<std::size_t>(t.v[k])] += n;
  }
  return sums;
}

// A vertex's identity in the file: its position, normal and texture
// coordinate indices (the last two -1 when absent).
struct vertex_key {
  int v, n, t;
  bool operator==(const vertex_key&) const = default;
};
struct vertex_key_hash {
  std::size_t operator()(const vertex_key& k) const {
    const std::uint64_t a = (std::uint64_t(std::uint32_t(k.v)) << 32) | std::uint32_t(k.n + 1);
    return std::hash<std::uint64_t>()(a) ^
           (std::hash<std::uint32_t>()(std::uint32_t(k.t + 1)) * 0x9e3779b97f4a7c15ull);
  }
};

// Pass 3: one vertex per (position, normal or none, texture coordinate or
// none), numbered in order of first use, which is glref's vertex order.
// `with_uvs`: the mesh keeps each vertex's (u, v).
void add_vertices(const tinyobj::attrib_t& at, const std::vector<triangle>& tris,
                  const std::vector<glm::dvec3>& sums, bool with_uvs, mesh& m) {
  std::unordered_map<vertex_key, std::uint32_t, vertex_key_hash> vertex_of;
  vertex_of.reserve(tris.size() * 2);
  m.indices.reserve(tris.size() * 3);
  m.triangle_material.reserve(tris.size());
  for (const triangle& t : tris) {
    for (int k = 0; k < 3; ++k) {
      const vertex_key key{t.v[k], t.n[k], with_uvs ? t.t[k] : -1};
      auto [it, inserted] = vertex_of.try_emplace(key, static_cast<std::uint32_t>(m.positions.size()));
      if (inserted) {
        m.positions.push_back(position_of(at, t.v[k]));
        if (t.n[k] >= 0) {
          const std::size_t q = 3 * static_cast<std::size_t>(t.n[k]);
          m.normals.push_back(unit_or_zero(glm::dvec3(at.normals[q], at.normals[q + 1], at.normals[q + 2])));
        } else {
          m.normals.push_back(unit_or_zero(sums[static_cast<std::size_t>(t.v[k])]));
        }
        if (with_uvs) {
          const std::size_t q = 2 * static_cast<std::size_t>(key.t);
          m.uvs.push_back(key.t >= 0 ? glm::vec2(at.texcoords[q], at.texcoords[q + 1]) : glm::vec2(0.0f));
        }
      }
      m.indices.push_back(it->second);
    }
    m.triangle_material.push_back(t.material);
    if (with_uvs) m.triangle_has_uv.push_back(t.t[0] >= 0 && t.t[1] >= 0 && t.t[2] >= 0 ? 1 : 0);
  }
}

// The mesh of the kept triangles: bounds over every position (used or not),
// Kd and texture per material, then the normals and vertices.
std::shared_ptr<mesh> build_mesh(const std::string& name, const tiny_obj& tiny,
                                 const std::vector<triangle>& tris, const std::filesystem::path& mtl_dir,
                                 const obj_limits& limits, std::vector<std::string>& warnings) {
  auto m = std::make_shared<mesh>();
  m->name = name;
  const std::size_t nv = tiny.at.vertices.size() / 3;
  for (std::size_t i = 0; i < nv; ++i) m->bounds.add(position_of(tiny.at, static_cast<int>(i)));
  m->materials.reserve(tiny.materials.size() + 1);
  for (const auto& tm : tiny.materials)
    m->materials.emplace_back(tm.diffuse[0], tm.diffuse[1], tm.diffuse[2]);
  m->material_textures.resize(m->materials.size());
  m->material_texture_names.resize(m->materials.size());
  load_material_textures(tiny.materials, mtl_dir, name + ": ", limits, *m, warnings);
  // Texture coordinates are kept when the file has any: a texture, the
  // MTL's or a level's, may be applied to them.
  const bool with_uvs =
      !tiny.at.texcoords.empty() || std::any_of(m->material_textures.begin(), m->material_textures.end(),
                                                [](const auto& t) { return t != nullptr; });
  add_vertices(tiny.at, tris, normal_sums(tiny.at, tris), with_uvs, *m);
  return m;
}

// Everything after reading: check, parse, and build the mesh exactly as
// glref's load_mesh does (same triangles, normals, Kd and vertex order).
result<loaded_mesh> parse_obj(const char* data, std::size_t size, const std::string& name,
                              const std::filesystem::path& mtl_dir, const obj_limits& limits) {
  const std::string prefix = name + ": ";
  if (size > limits.max_bytes) {
    return error{prefix + "file is " + std::to_string(size) + " bytes, over the limit of " +
                 std::to_string(limits.max_bytes) + " bytes"};
  }
  const std::uint64_t triangle_limit = triangle_limit_of(limits);
  auto scan = scan_obj(data, size, prefix, limits);
  if (!scan) return scan.err();
  if (scan->triangles > triangle_limit)
    return error{over_triangle_limit(prefix, scan->triangles, triangle_limit, limits.max_triangles_name)};
  std::string without_skin_weights;
  if (scan->skin_weight_lines > 0) data = comment_out_skin_weights(data, size, without_skin_weights);

  auto tiny = run_tinyobjloader(data, size, prefix, mtl_dir, limits.max_bytes);
  if (!tiny) return tiny.err();
  loaded_mesh out;
  out.warnings = parse_warnings(*scan, *tiny, prefix);
  auto tiny_triangles =
      count_triangulated(*tiny, scan->triangles, triangle_limit, prefix, limits, out.warnings);
  if (!tiny_triangles) return tiny_triangles.err();
  if (auto bad = non_finite_vertex(tiny->at, prefix)) return *bad;
  const kept_triangles kept = collect_triangles(*tiny, *tiny_triangles);
  if (auto none = report_left_out(kept, prefix, out.warnings)) return *none;
  out.mesh = build_mesh(name, *tiny, kept.tris, mtl_dir, limits, out.warnings);
  return out;
}

}  // namespace

result<loaded_mesh> load_obj(const std::filesystem::path& path, const obj_limits& limits) {
  auto text = read_bounded(path, limits.max_bytes);
  if (!text) return text.err();
  // glref looks for MTL files in "." when the path has no folder part.
  const std::filesystem::path folder = path.has_parent_path() ? path.parent_path() : ".";
  return parse_obj(text->data(), text->size(), path.string(), folder, limits);
}

result<loaded_mesh> load_obj_from_string(const std::string& obj_text, const std::string& name,
                                         const std::filesystem::path& mtl_dir, const obj_limits& limits) {
  return parse_obj(obj_text.data(), obj_text.size(), name, mtl_dir, limits);
}

}  // namespace roomcast::render
