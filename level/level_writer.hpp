#pragma once

#include <string>
#include <string_view>
#include <utility>
#include <vector>

#include <boost/json/object.hpp>
#include <boost/json/value.hpp>

#include "level/level.hpp"

namespace roomcast::level {

// One object in its scene-object form (as in scene_to_json's lists), every
// field written; the id is left out when empty. Edit ops and welcome use the
// same writers, so both spell values alike.
boost::json::object model_to_json(const model_doc& model);
boost::json::object sprite_to_json(const sprite_doc& sprite);
boost::json::object light_to_json(const light_doc& light);
// The fields an object of `noun` ("model", "light" or "sprite") is written
// without while they hold their default (so that files from before them keep
// their bytes), each with that default: an op that must set such a field
// says the default where the object's JSON says nothing.
std::vector<std::pair<std::string_view, boost::json::value>> omitted_defaults(std::string_view noun);
boost::json::object sun_to_json(const sun_doc& sun);
// The ambient value, as scene_to_json writes numbers (an integral one as an integer).
boost::json::value ambient_to_json(double ambient);

// The level's own fields as set_level carries them, every one written:
// name, ambient, spawn, fov, background, shadows.
boost::json::object level_settings_to_json(const level_doc& level);

// The protocol's scene object: models, sprites, lights, sun (only when there is
// one), ambient, spawn, fov, background, every field written; shadows only
// when on. Integral numbers
// are stored as integers.
boost::json::object scene_to_json(const level_doc& level);

// The level file's text. Always the same bytes for the same document, and
// parse_level gives the document back exactly. Keys in this order: format,
// version, name, fov, background, ambient, spawn, sun (left out when there is
// none), lights, models, sprites; within an object the order of scene_to_json.
// Two-space indent, one light, model or sprite per line; numbers in their
// shortest round-trip form; ends with a newline.
std::string serialize_level(const level_doc& level);

}  // namespace roomcast::level
