#include "level/asset_listing.hpp"

#include <algorithm>
#include <fstream>
#include <set>
#include <sstream>
#include <system_error>

#include "common/files.hpp"
#include "common/paths.hpp"
#include "level/names.hpp"

namespace roomcast::level {
namespace {

namespace fs = std::filesystem;

bool is_hidden(const fs::path& p) {
  const std::string name = p.filename().string();
  return !name.empty() && name.front() == '.';
}

// A regular file that, with symlinks resolved, still lies under root.
bool is_listable_file(const fs::directory_entry& entry, const fs::path& root) {
  std::error_code ec;
  if (!entry.is_regular_file(ec) || ec) return false;
  if (!entry.is_symlink(ec)) return !ec;
  const fs::path real = fs::canonical(entry.path(), ec);
  return !ec && common::is_within(root, real);
}

// Whether one of the text's lines starts with `keyword` and a blank; calls
// fn(rest of the line) for each such line until fn returns true.
template <class Fn>
bool any_statement(const std::string& text, std::string_view keyword, Fn fn) {
  std::istringstream lines(text);
  std::string line;
  while (std::getline(lines, line)) {
    const std::size_t first = line.find_first_not_of(" \t");
    if (first == std::string::npos || line.compare(first, keyword.size(), keyword) != 0) continue;
    const std::size_t after = first + keyword.size();
    if (after >= line.size() || (line[after] != ' ' && line[after] != '\t')) continue;
    if (fn(line.substr(after + 1))) return true;
  }
  return false;
}

}  // namespace

std::vector<std::string> obj_texture_images(const fs::path& obj, const fs::path& root) {
  std::ifstream in(obj, std::ios::binary);
  std::string head(textured_scan_bytes, '\0');
  in.read(head.data(), std::streamsize(head.size()));
  head.resize(std::size_t(in.gcount()));
  std::vector<std::string> out;
  std::set<std::string> seen;  // a library may name thousands of images
  const fs::path folder = obj.parent_path();
  any_statement(head, "mtllib", [&](const std::string& names) {
    std::istringstream each(names);
    std::string name;
    while (each >> name) {
      const fs::path mtl = folder / fs::path(name).relative_path();
      if (!common::resolves_within(root, mtl)) continue;
      auto text = common::read_bounded(mtl, max_scanned_mtl_bytes);
      if (!text) continue;
      any_statement(*text, "map_Kd", [&](const std::string& rest) {
        std::istringstream words(rest);
        std::string word, last;
        while (words >> word) last = word;
        if (last.empty()) return false;
        const fs::path image = folder / fs::path(last).relative_path();
        if (!common::resolves_within(root, image)) return false;
        std::string relative = image.lexically_normal().lexically_relative(root).generic_string();
        if (seen.insert(relative).second) out.push_back(std::move(relative));
        return false;
      });
    }
    return false;
  });
  return out;
}

std::vector<level_entry> list_levels(const fs::path& root) {
  std::vector<level_entry> out;
  std::error_code ec;
  fs::directory_iterator it(root, fs::directory_options::skip_permission_denied, ec);
  std::size_t seen = 0;
  for (; !ec && it != fs::directory_iterator() && seen < max_listing_entries; it.increment(ec), ++seen) {
    // Only the files whose names load_level takes (level_name_of): no
    // hidden files, backups ("x.json.bak"), "my level.json" or "a.JSON".
    const std::string file = it->path().filename().string();
    if (!file.ends_with(level_file_extension)) continue;
    auto name = level_name_of(file);
    if (!name || !is_listable_file(*it, root)) continue;
    out.push_back({std::move(*name), file});
  }
  std::sort(out.begin(), out.end(), [](const auto& a, const auto& b) { return a.name < b.name; });
  return out;
}

asset_listing list_assets(const fs::path& root) {
  asset_listing out;
  std::error_code ec;
  fs::recursive_directory_iterator it(root, fs::directory_options::skip_permission_denied, ec);
  std::size_t seen = 0;
  for (; !ec && it != fs::recursive_directory_iterator() && seen < max_listing_entries;
       it.increment(ec), ++seen) {
    const fs::directory_entry& entry = *it;
    std::error_code tec;
    if (entry.is_directory(tec)) {
      if (is_hidden(entry.path()) || it.depth() + 1 >= max_listing_depth) it.disable_recursion_pending();
      continue;
    }
    if (is_hidden(entry.path())) continue;
    const asset_kind kind = asset_kind_of(entry.path().filename().string());
    if (kind != asset_kind::model && kind != asset_kind::texture) continue;
    if (!is_listable_file(entry, root)) continue;
    std::string relative = entry.path().lexically_relative(root).generic_string();
    const std::uintmax_t size = entry.file_size(tec);
    out.bytes[relative] = tec ? 0 : std::uint64_t(size);
    (kind == asset_kind::model ? out.models : out.textures).push_back(std::move(relative));
  }
  std::sort(out.models.begin(), out.models.end());
  std::sort(out.textures.begin(), out.textures.end());
  for (const std::string& m : out.models) {
    auto images = obj_texture_images(root / m, root);
    if (images.empty()) continue;
    out.textured_models.push_back(m);
    out.texture_images.emplace(m, std::move(images));
  }
  return out;
}

}  // namespace roomcast::level
