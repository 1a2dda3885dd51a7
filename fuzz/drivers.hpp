#pragma once

#include <string>
#include <string_view>

namespace roomcast::fuzz {

// One input through one parser, as the fuzz targets and the regression tests
// run it. Each driver also checks what the parser promises of a result (a
// level reads back as itself, a mesh indexes only its own vertices, ...) and
// aborts with a message on stderr when a promise is broken, so that a broken
// promise is a crash the fuzzer keeps.

// What the parser said: a value, or an error and its message.
struct outcome {
  bool ok = false;
  std::string error;
};

// A client text message (parse_client_message); an edit that parses is then
// applied to a small level with apply_edit, and undone with its inverse.
outcome run_protocol(std::string_view input);

// A level file's text (parse_level).
outcome run_level(std::string_view input);

// An OBJ file (load_obj_from_string). The text after the first line that is
// exactly "#mtl" is the material library "m.mtl", written beside the OBJ in a
// temporary folder so that `mtllib m.mtl` reads it; in that, the bytes after
// a line "#img" are an image written as "img.png" and "img.jpg". The folder
// also holds good.png, good.jpg, broken.png and big.png (over the driver's
// texture limit) for `map_Kd` to name. A mesh with a texture is drawn once,
// small, so the textured kernels see what the loader made of the input.
outcome run_obj(std::string_view input);

// A glTF file (load_gltf_from_memory): binary when it starts with "glTF",
// else JSON. Its URIs are looked for in run_obj's folder, which also holds
// buf.bin (one triangle's three float positions, then the 16-bit indices
// 0 1 2 0); the mesh is checked as run_obj checks one.
outcome run_gltf(std::string_view input);

// The lines that separate an OBJ from its MTL, and the MTL from an image, in run_obj's input.
inline constexpr std::string_view obj_mtl_separator = "\n#mtl\n";
inline constexpr std::string_view mtl_image_separator = "\n#img\n";

}  // namespace roomcast::fuzz
