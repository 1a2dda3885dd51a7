#include "renderer/gltf_loader.hpp"

#include <algorithm>
#include <cstring>
#include <exception>
#include <map>
#include <memory>
#include <set>
#include <span>
#include <utility>
#include <vector>

#include <glm/gtc/quaternion.hpp>
#include <glm/gtc/type_ptr.hpp>
#include <glm/mat4x4.hpp>

// Declarations only: the code is Debian's libtinygltf (its JSON parser is
// nlohmann's). Images are decoded by the renderer's own PNG and JPEG
// decoders (the image loader below), so textures obey the same limits and
// give the same texels whether a model is an OBJ or a glTF.
#include <tiny_gltf.h>

#include "common/files.hpp"
#include "common/paths.hpp"
#include "common/text.hpp"
#include "renderer/gltf_mesh.hpp"
#include "renderer/image_io.hpp"
#include "renderer/texture.hpp"

namespace roomcast::render {
namespace {

namespace fs = std::filesystem;

// What tinygltf's file and image callbacks see and leave behind for one load.
struct load_context {
  fs::path dir;   // where the file's URIs are looked for (empty: none allowed)
  fs::path root;  // every file read must lie inside it
  const obj_limits* limits = nullptr;
  std::uint64_t bytes_left = 0;  // of max_bytes, after the file itself
  std::string prefix;
  std::optional<std::string> fatal;  // a URI out of the folder, or over the byte limit
  // The model tinygltf is filling: its buffers and views are read before its images.
  const tinygltf::Model* model = nullptr;
  std::vector<std::shared_ptr<const texture>> images;
  std::vector<std::string> warnings;

  std::string shown(const std::string& path) const {
    if (dir.empty()) return path;
    const std::string inside =
        fs::path(path).lexically_normal().lexically_relative(dir.lexically_normal()).generic_string();
    return inside.empty() ? path : inside;
  }
};

// tinygltf asks whether a file exists before it reads it; a path that leaves
// the folder is refused here, so nothing outside is even looked at.
bool file_exists(const std::string& path, void* user) {
  auto& ctx = *static_cast<load_context*>(user);
  if (ctx.dir.empty()) {
    if (!ctx.fatal)
      ctx.fatal = ctx.prefix + "it names the file '" + path + "', and a file on its own may name none";
    return false;
  }
  // Lexically first (the file need not exist for its name to lead out),
  // then through symlinks for a file that does.
  const fs::path normal = fs::path(path).lexically_normal();
  const fs::path inside = normal.lexically_relative(ctx.root.lexically_normal());
  std::error_code ec;
  const bool exists = fs::is_regular_file(normal, ec);
  if (inside.empty() || *inside.begin() == ".." || (exists && !common::resolves_within(ctx.root, normal))) {
    if (!ctx.fatal)
      ctx.fatal = ctx.prefix + "the URI '" + ctx.shown(path) + "' leads out of the levels folder";
    return false;
  }
  return exists;
}

// glTF URIs are not shell words: no expansion (tinygltf's own does none either).
std::string expand_file_path(const std::string& path, void*) {
  return path;
}

bool read_whole_file(std::vector<unsigned char>* out, std::string* err, const std::string& path, void* user) {
  auto& ctx = *static_cast<load_context*>(user);
  if (!file_exists(path, user)) return false;
  auto bytes = common::read_bounded(path, ctx.bytes_left);
  if (!bytes) {
    if (bytes.message().find("over the limit") != std::string::npos && !ctx.fatal)
      ctx.fatal = ctx.prefix + "with '" + ctx.shown(path) + "' it is over the limit of " +
                  std::to_string(ctx.limits->max_bytes) + " bytes";
    if (err) *err += bytes.message();
    return false;
  }
  ctx.bytes_left -= bytes->size();
  out->assign(bytes->begin(), bytes->end());
  return true;
}

bool write_whole_file(std::string* err, const std::string&, const std::vector<unsigned char>&, void*) {
  if (err) *err += "writing is not allowed";
  return false;
}

// tinygltf's image callback: each image decoded once, by its bytes (PNG or
// JPEG), into a texture with its mip chain. An image that cannot be used is
// a warning and its materials draw untextured, as for an OBJ's map_Kd.
bool load_image(tinygltf::Image* image, int index, std::string*, std::string*, int, int,
                const unsigned char* bytes, int size, void* user) {
  auto& ctx = *static_cast<load_context*>(user);
  if (index < 0) return true;
  if (ctx.images.size() <= std::size_t(index)) ctx.images.resize(std::size_t(index) + 1);
  const std::string where = ctx.prefix + "image " + std::to_string(index);
  // tinygltf 2.7 hands over an image's buffer view without checking that it
  // lies inside its buffer (the fuzzer found a read past the end), so that
  // is checked here before a byte is read.
  if (image->bufferView >= 0 && ctx.model) {
    const auto& views = ctx.model->bufferViews;
    const auto* view =
        std::size_t(image->bufferView) < views.size() ? &views[std::size_t(image->bufferView)] : nullptr;
    const auto* buffer = view && view->buffer >= 0 && std::size_t(view->buffer) < ctx.model->buffers.size()
                             ? &ctx.model->buffers[std::size_t(view->buffer)]
                             : nullptr;
    if (!buffer || view->byteOffset > buffer->data.size() ||
        view->byteLength > buffer->data.size() - view->byteOffset) {
      ctx.warnings.push_back(where +
                             " not loaded: its buffer view lies outside its buffer; drawn untextured");
      return true;
    }
  }
  const std::span<const std::uint8_t> data(bytes, std::size_t(std::max(size, 0)));
  const image_limits il{ctx.limits->max_texture_file_bytes, ctx.limits->max_texture_pixels};
  const bool png = data.size() >= 4 && std::memcmp(data.data(), "\x89PNG", 4) == 0;
  const bool jpeg = data.size() >= 2 && data[0] == 0xff && data[1] == 0xd8;
  const std::string what =
      where + (image->uri.empty() || tinygltf::IsDataURI(image->uri) ? "" : " '" + image->uri + "'");
  if (!png && !jpeg) {
    ctx.warnings.push_back(what + " not loaded: it is neither a PNG nor a JPEG; drawn untextured");
    return true;
  }
  auto decoded = png ? decode_png(data, il) : decode_jpeg(data, il);
  if (!decoded || decoded->width <= 0 || decoded->height <= 0) {
    std::string why = decoded ? std::string("the image is empty") : decoded.message();
    if (why.find("more than the limit") != std::string::npos && !ctx.limits->max_texture_pixels_name.empty())
      why += " (" + ctx.limits->max_texture_pixels_name + ")";
    ctx.warnings.push_back(what + " not loaded: " + why + "; drawn untextured");
    return true;
  }
  ctx.images[std::size_t(index)] = std::make_shared<const texture>(make_texture(*decoded));
  return true;
}

// Runs tinygltf over the bytes with the callbacks above.
result<tinygltf::Model> parse(std::string_view bytes, bool binary, load_context& ctx) {
  tinygltf::TinyGLTF loader;
  loader.SetFsCallbacks({&file_exists, &expand_file_path, &read_whole_file, &write_whole_file, &ctx});
  loader.SetImageLoader(&load_image, &ctx);
  tinygltf::Model model;
  ctx.model = &model;
  std::string err, warn;
  bool ok = false;
  try {
    const std::string base = ctx.dir.empty() ? std::string() : ctx.dir.string();
    const auto* data = reinterpret_cast<const unsigned char*>(bytes.data());
    ok = binary ? loader.LoadBinaryFromMemory(&model, &err, &warn, data, unsigned(bytes.size()), base)
                : loader.LoadASCIIFromString(&model, &err, &warn, bytes.data(), unsigned(bytes.size()), base);
  } catch (const std::exception& e) {
    err = e.what();
  }
  ctx.model = nullptr;  // the model is moved out below
  if (ctx.fatal) return error{*ctx.fatal};
  while (!err.empty() && (err.back() == '\n' || err.back() == ' ')) err.pop_back();
  if (!ok) return error{ctx.prefix + (err.empty() ? std::string("tinygltf could not read it") : err)};
  return model;
}

// Compression and every other extension a file says it cannot be read
// without: the renderer has none of them.
std::optional<error> refuse_required(const tinygltf::Model& model, const std::string& prefix) {
  if (model.extensionsRequired.empty()) return std::nullopt;
  std::string names;
  for (const auto& e : model.extensionsRequired) {
    names += (names.empty() ? "" : ", ") + e;
    if (e == "KHR_draco_mesh_compression") names += " (Draco compression)";
    if (e == "EXT_meshopt_compression" || e == "KHR_meshopt_compression") names += " (meshopt compression)";
  }
  return error{prefix + "it requires " + names + ", which roomcast does not support"};
}

glm::dmat4 local_matrix(const tinygltf::Node& node) {
  if (node.matrix.size() == 16) return glm::make_mat4(node.matrix.data());
  glm::dmat4 m(1.0);
  if (node.translation.size() == 3)
    m = glm::translate(m, glm::dvec3(node.translation[0], node.translation[1], node.translation[2]));
  if (node.rotation.size() == 4)
    m *= glm::mat4_cast(
        glm::normalize(glm::dquat(node.rotation[3], node.rotation[0], node.rotation[1], node.rotation[2])));
  if (node.scale.size() == 3) m = glm::scale(m, glm::dvec3(node.scale[0], node.scale[1], node.scale[2]));
  return m;
}

// A mesh as one node places it.
struct instance {
  int mesh;
  glm::dmat4 world;
};

// The meshes of the scene's nodes with their world matrices, depth first.
// Nodes must form a tree (glTF's rule): one reached twice, which could make
// a cycle or an exponential number of copies, is an error.
result<std::vector<instance>> walk_nodes(const tinygltf::Model& model, const std::string& prefix) {
  std::vector<int> roots;
  const int scene = model.defaultScene >= 0 ? model.defaultScene : (model.scenes.empty() ? -1 : 0);
  if (scene >= 0 && std::size_t(scene) < model.scenes.size()) {
    roots = model.scenes[std::size_t(scene)].nodes;
  } else {
    // No scene: every node that is no child is a root.
    std::vector<bool> child(model.nodes.size(), false);
    for (const auto& n : model.nodes)
      for (int c : n.children)
        if (c >= 0 && std::size_t(c) < child.size()) child[std::size_t(c)] = true;
    for (std::size_t i = 0; i < child.size(); ++i)
      if (!child[i]) roots.push_back(int(i));
  }
  std::vector<instance> out;
  std::vector<bool> seen(model.nodes.size(), false);
  std::vector<std::pair<int, glm::dmat4>> stack;
  for (auto it = roots.rbegin(); it != roots.rend(); ++it) stack.emplace_back(*it, glm::dmat4(1.0));
  while (!stack.empty()) {
    auto [index, parent] = stack.back();
    stack.pop_back();
    if (index < 0 || std::size_t(index) >= model.nodes.size())
      return error{prefix + "node " + std::to_string(index) + " does not exist"};
    if (seen[std::size_t(index)])
      return error{prefix + "node " + std::to_string(index) +
                   " is reached twice: the node hierarchy must be a tree"};
    seen[std::size_t(index)] = true;
    const tinygltf::Node& node = model.nodes[std::size_t(index)];
    const glm::dmat4 world = parent * local_matrix(node);
    if (node.mesh >= 0) {
      if (std::size_t(node.mesh) >= model.meshes.size())
        return error{prefix + "node " + std::to_string(index) + " names mesh " + std::to_string(node.mesh) +
                     ", which does not exist"};
      out.push_back({node.mesh, world});
    }
    for (auto c = node.children.rbegin(); c != node.children.rend(); ++c) stack.emplace_back(*c, world);
  }
  return out;
}

std::string primitive_name(const tinygltf::Model& model, int mesh, std::size_t p) {
  const std::string& name = model.meshes[std::size_t(mesh)].name;
  return "primitive " + std::to_string(p) + " of mesh " + std::to_string(mesh) +
         (name.empty() ? "" : " '" + name + "'");
}

// Every drawn primitive must be triangles, and all of them together within
// the triangle limit; both are checked before anything is built.
std::optional<error> check_primitives(const tinygltf::Model& model, const std::vector<instance>& instances,
                                      const std::string& prefix, const obj_limits& limits) {
  static const std::map<int, std::string> modes = {{0, "POINTS"},         {1, "LINES"},
                                                   {2, "LINE_LOOP"},      {3, "LINE_STRIP"},
                                                   {5, "TRIANGLE_STRIP"}, {6, "TRIANGLE_FAN"}};
  std::uint64_t triangles = 0;
  for (const instance& in : instances) {
    const auto& prims = model.meshes[std::size_t(in.mesh)].primitives;
    for (std::size_t p = 0; p < prims.size(); ++p) {
      const int mode = prims[p].mode < 0 ? TINYGLTF_MODE_TRIANGLES : prims[p].mode;
      if (mode != TINYGLTF_MODE_TRIANGLES) {
        const auto name = modes.find(mode);
        return error{prefix + primitive_name(model, in.mesh, p) + " is in mode " +
                     (name == modes.end() ? std::to_string(mode) : name->second) +
                     "; only TRIANGLES are supported"};
      }
      const auto pos = prims[p].attributes.find("POSITION");
      const int counted =
          prims[p].indices >= 0 ? prims[p].indices : (pos == prims[p].attributes.end() ? -1 : pos->second);
      if (counted >= 0 && std::size_t(counted) < model.accessors.size())
        triangles += model.accessors[std::size_t(counted)].count / 3;
    }
  }
  const std::uint64_t limit =
      std::min<std::uint64_t>(limits.max_triangles, std::numeric_limits<std::uint32_t>::max() / 3);
  if (triangles > limit)
    return error{prefix + std::to_string(triangles) + " triangles, over the limit of " +
                 std::to_string(limit) + " triangles" +
                 (limits.max_triangles_name.empty() ? "" : " (" + limits.max_triangles_name + ")")};
  if (triangles == 0) return error{prefix + "no triangles to draw (the scene's nodes hold no mesh with any)"};
  return std::nullopt;
}

// What a file holds that the renderer reads but does not draw; one warning names it all.
std::string ignored_features(const tinygltf::Model& model, const std::vector<instance>& instances) {
  std::set<std::string> found;
  for (const auto& m : model.materials) {
    const auto& pbr = m.pbrMetallicRoughness;
    if (pbr.metallicFactor != 1.0 || pbr.roughnessFactor != 1.0 || pbr.metallicRoughnessTexture.index >= 0)
      found.insert("metallic/roughness");
    if (m.normalTexture.index >= 0) found.insert("normal textures");
    if (m.occlusionTexture.index >= 0) found.insert("occlusion textures");
    if (m.emissiveTexture.index >= 0 ||
        std::any_of(m.emissiveFactor.begin(), m.emissiveFactor.end(), [](double v) { return v != 0.0; }))
      found.insert("emission");
    if (!m.alphaMode.empty() && m.alphaMode != "OPAQUE") found.insert("alphaMode " + m.alphaMode);
    if (pbr.baseColorFactor.size() == 4 && pbr.baseColorFactor[3] != 1.0) found.insert("base colour alpha");
    if (m.doubleSided) found.insert("doubleSided");
    if (pbr.baseColorTexture.index >= 0 && pbr.baseColorTexture.texCoord != 0)
      found.insert("texCoord other than 0");
  }
  for (const instance& in : instances)
    for (const auto& p : model.meshes[std::size_t(in.mesh)].primitives) {
      for (const auto& [name, accessor] : p.attributes)
        if (name != "POSITION" && name != "NORMAL" && name != "TEXCOORD_0") found.insert(name);
      if (!p.targets.empty()) found.insert("morph targets");
    }
  if (!model.animations.empty()) found.insert("animations");
  if (!model.skins.empty()) found.insert("skins");
  if (!model.cameras.empty()) found.insert("cameras");
  if (!model.samplers.empty())
    found.insert("samplers (textures always repeat, filtered as docs/rendering.md says)");
  for (const auto& e : model.extensionsUsed) found.insert(e);
  std::string out;
  for (const auto& f : found) out += (out.empty() ? "" : ", ") + f;
  return out;
}

// Mesh material i + 1 is glTF material i: its baseColorFactor (alpha aside)
// and its baseColorTexture's image; material 0 is glTF's default (white).
void add_materials(const tinygltf::Model& model, const load_context& ctx, mesh& m) {
  for (const auto& gm : model.materials) {
    const auto& f = gm.pbrMetallicRoughness.baseColorFactor;
    m.materials.emplace_back(f.size() >= 3 ? glm::vec3(float(f[0]), float(f[1]), float(f[2]))
                                           : glm::vec3(1.0f));
    std::shared_ptr<const texture> tex;
    std::string name;
    const int t = gm.pbrMetallicRoughness.baseColorTexture.index;
    if (t >= 0 && std::size_t(t) < model.textures.size()) {
      const int source = model.textures[std::size_t(t)].source;
      if (source >= 0 && std::size_t(source) < ctx.images.size()) tex = ctx.images[std::size_t(source)];
      if (source >= 0 && std::size_t(source) < model.images.size()) {
        const auto& img = model.images[std::size_t(source)];
        name =
            !img.uri.empty() && !tinygltf::IsDataURI(img.uri) ? img.uri : "image " + std::to_string(source);
      }
    }
    m.material_textures.push_back(std::move(tex));
    m.material_texture_names.push_back(std::move(name));
  }
}

std::uint32_t material_of(const tinygltf::Primitive& p, const tinygltf::Model& model) {
  return p.material >= 0 && std::size_t(p.material) < model.materials.size() ? std::uint32_t(p.material) + 1
                                                                             : 0;
}

// The mesh of every instance's primitives, in node order.
result<loaded_mesh> build(const tinygltf::Model& model, const std::string& name, load_context& ctx) {
  const std::string& prefix = ctx.prefix;
  if (auto e = refuse_required(model, prefix)) return *e;
  auto instances = walk_nodes(model, prefix);
  if (!instances) return instances.err();
  if (auto e = check_primitives(model, *instances, prefix, *ctx.limits)) return *e;
  loaded_mesh out;
  out.warnings = std::move(ctx.warnings);
  if (auto ignored = ignored_features(model, *instances); !ignored.empty())
    out.warnings.push_back(prefix + "ignored (not drawn): " + ignored);
  auto m = std::make_shared<mesh>();
  m->name = name;
  add_materials(model, ctx, *m);
  bool with_uvs = m->textured();
  for (const instance& in : *instances)
    for (const auto& p : model.meshes[std::size_t(in.mesh)].primitives)
      with_uvs = with_uvs || p.attributes.count("TEXCOORD_0");
  gltf::primitive_counts counts;
  for (const instance& in : *instances) {
    const auto& prims = model.meshes[std::size_t(in.mesh)].primitives;
    for (std::size_t p = 0; p < prims.size(); ++p)
      if (auto e = gltf::add_primitive(model, prims[p], in.world, material_of(prims[p], model), with_uvs,
                                       prefix + primitive_name(model, in.mesh, p), *m, counts))
        return *e;
  }
  if (counts.bad_triangles)
    out.warnings.push_back(prefix + "skipped " + std::to_string(counts.bad_triangles) +
                           " triangle(s) with an out-of-range vertex index");
  if (counts.left_over_indices)
    out.warnings.push_back(prefix + "ignored " + std::to_string(counts.left_over_indices) +
                           " index(es) past the last whole triangle");
  if (m->indices.empty()) return error{prefix + "no usable triangles"};
  out.mesh = std::move(m);
  return out;
}

result<loaded_mesh> load(std::string_view bytes, const std::string& name, const fs::path& dir,
                         const obj_limits& limits) {
  load_context ctx;
  ctx.prefix = name + ": ";
  if (bytes.size() > limits.max_bytes)
    return error{ctx.prefix + "file is " + std::to_string(bytes.size()) + " bytes, over the limit of " +
                 std::to_string(limits.max_bytes) + " bytes"};
  if (bytes.size() > std::numeric_limits<unsigned>::max()) return error{ctx.prefix + "file is too large"};
  ctx.dir = dir;
  ctx.root = limits.texture_root.empty() ? dir : limits.texture_root;
  ctx.limits = &limits;
  ctx.bytes_left = limits.max_bytes - bytes.size();
  auto model = parse(bytes, common::ends_with_icase(name, ".glb"), ctx);
  if (!model) return model.err();
  return build(*model, name, ctx);
}

}  // namespace

bool is_gltf_name(const fs::path& path) {
  const std::string n = path.filename().string();
  return common::ends_with_icase(n, ".glb") || common::ends_with_icase(n, ".gltf");
}

result<loaded_mesh> load_gltf(const fs::path& path, const obj_limits& limits) {
  auto bytes = common::read_bounded(path, limits.max_bytes);
  if (!bytes) return error{path.string() + ": " + bytes.message()};
  return load(*bytes, path.string(), path.has_parent_path() ? path.parent_path() : fs::path("."), limits);
}

result<loaded_mesh> load_gltf_from_memory(std::string_view bytes, const std::string& name,
                                          const fs::path& dir, const obj_limits& limits) {
  return load(bytes, name, dir, limits);
}

result<loaded_mesh> load_model(const fs::path& path, const obj_limits& limits) {
  return is_gltf_name(path) ? load_gltf(path, limits) : load_obj(path, limits);
}

}  // namespace roomcast::render
