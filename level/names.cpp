#include "level/names.hpp"

#include <algorithm>

#include "common/text.hpp"

namespace roomcast::level {
namespace {

bool is_name_char(char c) {
  return (c >= 'a' && c <= 'z') || (c >= 'A' && c <= 'Z') || (c >= '0' && c <= '9') || c == '_' || c == '-';
}

// 1..max_bytes of A-Z a-z 0-9 _ -: level and session names.
bool is_plain_name(std::string_view name, std::size_t max_bytes) {
  return !name.empty() && name.size() <= max_bytes && std::all_of(name.begin(), name.end(), is_name_char);
}

}  // namespace

bool is_level_name(std::string_view name) {
  return is_plain_name(name, max_level_name_bytes);
}

result<std::string> level_name_of(std::string_view given) {
  std::string_view name = given;
  if (name.ends_with(level_file_extension)) name.remove_suffix(level_file_extension.size());
  if (is_level_name(name)) return std::string(name);
  return error{common::quote(given) + " is not a level name (1.." + std::to_string(max_level_name_bytes) +
               " of A-Z a-z 0-9 _ -, optionally with \".json\")"};
}

bool names_obj_level(std::string_view given) {
  return asset_kind_of(given) == asset_kind::model;
}

bool is_session_name(std::string_view name) {
  return is_plain_name(name, max_session_name_bytes);
}

std::optional<std::string> check_session_name(std::string_view name) {
  if (is_session_name(name)) return std::nullopt;
  return common::quote(name) + " is not a session name (1.." + std::to_string(max_session_name_bytes) +
         " of A-Z a-z 0-9 _ -)";
}

asset_kind asset_kind_of(std::string_view file_name) {
  if (common::ends_with_icase(file_name, ".obj") || common::ends_with_icase(file_name, ".glb") ||
      common::ends_with_icase(file_name, ".gltf"))
    return asset_kind::model;
  if (common::ends_with_icase(file_name, ".mtl")) return asset_kind::material;
  if (common::ends_with_icase(file_name, ".bin")) return asset_kind::buffer;
  if (common::ends_with_icase(file_name, ".png") || common::ends_with_icase(file_name, ".jpg") ||
      common::ends_with_icase(file_name, ".jpeg"))
    return asset_kind::texture;
  return asset_kind::other;
}

std::optional<std::string> check_upload_name(std::string_view name) {
  const auto refuse = [&](const std::string& why) {
    return common::quote(name) + " is not an upload name: " + why;
  };
  if (name.empty() || name.size() > max_upload_name_bytes)
    return refuse("it must be 1.." + std::to_string(max_upload_name_bytes) + " bytes");
  if (!std::all_of(name.begin(), name.end(), [](char c) { return is_name_char(c) || c == '.'; }))
    return refuse("it may hold only letters, digits, '.', '_' and '-' (no folders)");
  if (name.front() == '.') return refuse("it may not start with '.'");
  if (asset_kind_of(name) == asset_kind::other)
    return refuse("it must end in .obj, .glb, .gltf, .bin, .mtl, .png, .jpg or .jpeg (in any case)");
  return std::nullopt;
}

}  // namespace roomcast::level
