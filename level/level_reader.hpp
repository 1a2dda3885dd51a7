#pragma once

#include <string>
#include <string_view>
#include <vector>

#include <boost/json/object.hpp>
#include <boost/json/value.hpp>

#include "common/result.hpp"
#include "level/level.hpp"

namespace roomcast::level {

struct parsed_level {
  level_doc level;
  std::vector<std::string> warnings;  // unknown fields, each naming the file and path
};

// Parses a level file ("format":"roomcast-level","version":1,"name", plus the
// scene object) or a bare scene object, and validates every field. Errors and
// warnings start with "<file_name>: " (left out if file_name is empty) and then
// name the field path and the rule, e.g. "default.json: models[2].scale:
// expected a number or [x,y,z]". Invalid JSON names the line. A null field is
// treated as absent. Ids missing from the file are assigned ("m1", "s1", "l1",
// ... skipping ids present); ids must be unique across models, sprites and
// lights (selection refers to an id alone). Never throws on any input.
result<parsed_level> parse_level(std::string_view json_text, std::string_view file_name);

// One model, sprite, light or sun object, or the ambient value, checked with
// the same field rules as parse_level, so an edit meets the limits a file
// does. Paths in messages start at the object's fields ("position[1]: must be
// a finite number within -1e6..1e6"); unknown fields are ignored; a model
// needs "asset", a sprite "texture" and "position", a light "position".
result<model_doc> read_model_object(const boost::json::object& o);
result<sprite_doc> read_sprite_object(const boost::json::object& o);
result<light_doc> read_light_object(const boost::json::object& o);
result<sun_doc> read_sun_object(const boost::json::object& o);
result<double> read_ambient_value(const boost::json::value& v);
// `base` with the level's own fields that `o` holds (name, ambient, spawn,
// fov, background, shadows) read over it with parse_level's rules; other
// fields are ignored.
result<level_doc> read_level_settings(const boost::json::object& o, level_doc base);

}  // namespace roomcast::level
