#pragma once

#include <array>
#include <cstddef>
#include <cstdint>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "common/result.hpp"

namespace roomcast::level {

// The level document: what a level file holds and what `welcome` sends as its
// scene object (docs/protocol.md "Scene object"). Plain data in protocol units
// (metres, degrees); the renderer's scene is built from it elsewhere.

using vec3 = std::array<double, 3>;

struct rgb {
  std::uint8_t r = 0, g = 0, b = 0;
  bool operator==(const rgb&) const = default;
};

// "#rrggbb", lowercase.
std::string to_hex(rgb c);
// Accepts "#rrggbb" in either case; anything else is nullopt.
std::optional<rgb> parse_hex_color(std::string_view text);

// Models, sprites and lights may carry a name a person gave them (the
// outliner shows it); empty: none, and the file leaves it out.
inline constexpr std::size_t max_object_name_bytes = 64;

// What models, sprites and lights share besides their id: the name a person
// gave them, the group (a folder in the outliner: objects with the same
// group select, move and duplicate as one; empty: none, at most
// max_object_name_bytes) and whether they are frozen (drawn, but a click or
// a box selection in the view passes through them). Each is written only
// when set, so that files from before them keep their bytes.

struct model_doc {
  std::string id;
  std::string name;
  std::string group;
  bool frozen = false;
  std::string asset;  // as written: relative to the level file's folder
  vec3 position{0, 0, 0};
  vec3 rotation{0, 0, 0};  // [rx, ry, rz] degrees
  vec3 scale{1, 1, 1};
  rgb color{200, 200, 200};
  std::string pivot = "base";  // "base", "center" or "origin"
  bool backface_cull = false;
  bool collide = true;       // walkers collide with its triangles (false: decor one walks through)
  bool cast_shadows = true;  // its triangles block light in a level with shadows
  // An image (.png, .jpg) as written, relative to the level file's folder,
  // drawn on every triangle of the model with `vt` in place of its
  // materials' own textures; empty: none.
  std::string texture;
  bool operator==(const model_doc&) const = default;
};

struct sprite_doc {
  std::string id;
  std::string name;
  std::string group;
  bool frozen = false;
  std::string texture;  // as written: relative to the level file's folder
  vec3 position{};
  std::array<double, 2> size{1, 1};
  std::optional<vec3> target;  // where it walks to, at `speed` m/s; none: it stands
  double speed = 1.0;
  bool loop = false;
  bool billboard = true;
  double yaw = 0;
  bool operator==(const sprite_doc&) const = default;
};

struct light_doc {
  std::string id;
  std::string name;
  std::string group;
  bool frozen = false;
  vec3 position{};
  double power = 5;
  rgb color{255, 255, 255};
  bool operator==(const light_doc&) const = default;
};

struct sun_doc {
  vec3 direction{0, -1, 0};  // the way its light travels
  double power = 0;
  rgb color{255, 255, 255};
  bool operator==(const sun_doc&) const = default;
};

struct camera_doc {
  vec3 position{0, 1.7, 4};
  double yaw = 0, pitch = 0;
  bool operator==(const camera_doc&) const = default;
};

struct level_doc {
  std::string name;
  std::vector<model_doc> models;
  std::vector<sprite_doc> sprites;
  std::vector<light_doc> lights;
  std::optional<sun_doc> sun;
  double ambient = 0;
  camera_doc spawn;
  double fov = 60;
  rgb background{0x20, 0x24, 0x28};
  bool shadows = false;  // drawn with shadows (docs/rendering.md "Shadows")
  bool operator==(const level_doc&) const = default;
};

// Limits on what one level may hold; a file beyond them is refused.
inline constexpr std::size_t max_models = 100000;
inline constexpr std::size_t max_sprites = 10000;
inline constexpr std::size_t max_lights = 1024;

// The level of docs/rendering.md "A bare OBJ as a level" for an OBJ whose vertex
// bounding box is [bbox_min, bbox_max] in object space. The centre and radius
// are of the box as placed (pivot "base" puts its bottom centre at the origin).
// The name is the asset's file stem. An empty or non-finite box is taken as a
// unit cube, a point as radius 1, and the light's power is capped at the
// level limit, so the result always passes parse_level.
level_doc bare_obj_level(std::string asset, const std::array<double, 3>& bbox_min,
                         const std::array<double, 3>& bbox_max);

}  // namespace roomcast::level
