#pragma once

#include <cstddef>
#include <cstdint>
#include <filesystem>
#include <map>
#include <string>
#include <vector>

namespace roomcast::level {

// What GET /api/levels and GET /api/assets show: the files a client may name
// in load_level, add_model and add_sprite. Read from disk on every call (files
// come and go beside the server), so nothing here is cached.

struct level_entry {
  std::string name;  // the file's stem, as load_level takes it
  std::string file;  // the file name under the levels root
};

struct asset_listing {
  std::vector<std::string> models;    // .obj in any case (asset_kind_of), relative to the root with '/'
  std::vector<std::string> textures;  // .png, .jpg and .jpeg in any case, likewise
  // The models whose material library gives a material a texture (map_Kd),
  // sorted: what the page marks as textured.
  std::vector<std::string> textured_models;
  // Per textured model, the images its library names (obj_texture_images).
  std::map<std::string, std::vector<std::string>> texture_images;
  // Every listed model's and image's size in bytes.
  std::map<std::string, std::uint64_t> bytes;
};

// The images that the material libraries the OBJ names, in one of its first
// lines (the first textured_scan_bytes), give its materials as textures
// (map_Kd, the file name at the end of the line, as the loader takes it):
// relative to root with '/', in the order the libraries name them, each
// once. Libraries and images that lie outside root are left out (the loader
// reads neither); an image is listed whether or not it exists, since a
// missing one is what the user needs to see. Cheap enough for every
// listing: it reads at most those bytes of the OBJ and each library of at
// most max_scanned_mtl_bytes.
inline constexpr std::size_t textured_scan_bytes = 64 * 1024;
inline constexpr std::uint64_t max_scanned_mtl_bytes = 1 << 20;
std::vector<std::string> obj_texture_images(const std::filesystem::path& obj,
                                            const std::filesystem::path& root);

// Bounds on the walk, so a huge or deep folder cannot stall an I/O thread.
inline constexpr int max_listing_depth = 8;
inline constexpr std::size_t max_listing_entries = 20000;  // entries looked at, per call

// Every level file directly under root (canonical), sorted by name: the
// regular files NAME.json whose NAME is a level name (level/names.hpp), so
// that exactly what is listed can be loaded. Other files (hidden ones,
// backups "*.json.bak", "my level.json", "a.JSON") and symlinks that lead out
// of the root are left out.
std::vector<level_entry> list_levels(const std::filesystem::path& root);

// The OBJ and image files under root (canonical), by asset_kind_of, the table
// uploads are checked with; at most max_listing_depth folders down, sorted.
// Hidden files and folders are skipped; folder symlinks are not followed and
// file symlinks are listed only when they stay under root.
asset_listing list_assets(const std::filesystem::path& root);

}  // namespace roomcast::level
