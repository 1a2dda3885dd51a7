#include "level/asset_upload.hpp"

#include <unistd.h>

#include <array>
#include <cerrno>
#include <span>

#include "common/durable_file.hpp"
#include "common/files.hpp"
#include "level/level.hpp"
#include "level/level_files.hpp"
#include "renderer/gltf_loader.hpp"
#include "renderer/image_io.hpp"
#include "renderer/obj_loader.hpp"

namespace roomcast::level {
namespace {

namespace fs = std::filesystem;

// The statements of an MTL file that tinyobjloader reads (or knowingly skips).
bool is_mtl_statement(std::string_view word) {
  static constexpr std::array<std::string_view, 26> known = {
      "newmtl", "Ka", "Kd",    "Ks",   "Ke",    "Kt",     "Ns",        "Ni",   "d",
      "Tr",     "Tf", "illum", "bump", "disp",  "refl",   "decal",     "norm", "Pr",
      "Pm",     "Ps", "Pc",    "Pcr",  "aniso", "anisor", "sharpness", "Km"};
  if (word.starts_with("map_")) return true;
  for (std::string_view k : known)
    if (word == k) return true;
  return false;
}

// What the renderer would say about the file, before anything is written.
upload_outcome validate(std::string_view name, const std::string& bytes, const fs::path& uploads_dir,
                        const render::obj_limits& obj_limits) {
  upload_outcome out;
  out.result = upload_outcome::status::invalid_file;
  const std::string shown(name);
  const asset_kind kind = asset_kind_of(name);
  if (kind == asset_kind::model) {
    // The uploads folder is where a previously uploaded MTL (or glTF buffer) would be.
    auto loaded = render::is_gltf_name(shown)
                      ? render::load_gltf_from_memory(bytes, shown, uploads_dir, obj_limits)
                      : render::load_obj_from_string(bytes, shown, uploads_dir, obj_limits);
    if (!loaded) {
      out.message = loaded.message();
      return out;
    }
    out.warnings = std::move(loaded->warnings);
  } else if (kind == asset_kind::texture) {
    const std::span<const std::uint8_t> data(reinterpret_cast<const std::uint8_t*>(bytes.data()),
                                             bytes.size());
    auto decoded = render::is_jpeg_name(shown) ? render::decode_jpeg(data) : render::decode_png(data);
    if (!decoded) {
      out.message = shown + ": " + decoded.message();
      return out;
    }
  } else if (kind == asset_kind::buffer) {
    // A glTF's buffer is any bytes; the .gltf naming it is checked against it.
  } else if (auto e = check_mtl_text(bytes, shown, out.warnings)) {
    out.message = *e;
    return out;
  }
  out.result = upload_outcome::status::stored;
  return out;
}

}  // namespace

std::optional<std::string> check_mtl_text(const std::string& text, const std::string& name,
                                          std::vector<std::string>& warnings) {
  std::size_t line_no = 1;
  std::size_t start = 0;
  while (start <= text.size()) {
    std::size_t end = text.find('\n', start);
    if (end == std::string::npos) end = text.size();
    std::string_view line(text.data() + start, end - start);
    const std::string where = name + ":" + std::to_string(line_no) + ": ";
    for (char c : line) {
      const auto u = static_cast<unsigned char>(c);
      if ((u < 0x20 && c != '\t' && c != '\r') || u == 0x7f) return where + "not text (a control byte)";
    }
    const std::size_t first = line.find_first_not_of(" \t\r");
    if (first != std::string_view::npos && line[first] != '#') {
      const std::string_view rest = line.substr(first);
      const std::string_view word = rest.substr(0, rest.find_first_of(" \t\r"));
      if (!is_mtl_statement(word))
        warnings.push_back(where + "unknown statement '" + std::string(word) + "'");
    }
    start = end + 1;
    ++line_no;
  }
  return std::nullopt;
}

namespace {

// Where an upload of `name` goes: the uploads folder and the file, both
// resolved under the root (so a symlinked assets/ or uploads/ folder cannot
// lead a lookup or a write out of it); the outcome's status is `failed` when
// both are had.
upload_outcome place_of(const fs::path& root, std::string_view name, fs::path& dir, fs::path& file) {
  upload_outcome out;
  if (auto e = check_upload_name(name)) {
    out.result = upload_outcome::status::invalid_name;
    out.message = *e;
    return out;
  }
  out.asset = std::string(uploads_folder) + "/" + std::string(name);
  auto d = resolve_under_root(root, root, uploads_folder);
  auto f = resolve_under_root(root, root, out.asset);
  if (!d || !f) {
    out.result = upload_outcome::status::outside;
    out.message = !d ? d.message() : f.message();
    return out;
  }
  dir = *d;
  file = *f;
  return out;
}

// As place_of, for a file that must be there already: a regular file (not
// a symlink) in the uploads folder, else not_found.
upload_outcome stored_place_of(const fs::path& root, std::string_view name, fs::path& dir, fs::path& file) {
  upload_outcome out = place_of(root, name, dir, file);
  if (out.result != upload_outcome::status::failed) return out;
  std::error_code ec;
  if (file.parent_path() != dir || fs::symlink_status(file, ec).type() != fs::file_type::regular) {
    out.result = upload_outcome::status::not_found;
    out.message = out.asset + " is not an uploaded file";
  }
  return out;
}

}  // namespace

upload_outcome store_upload(const fs::path& root, std::string_view name, const std::string& bytes,
                            const render::obj_limits& obj_limits) {
  fs::path dir, file;
  upload_outcome out = place_of(root, name, dir, file);
  if (out.result != upload_outcome::status::failed) return out;
  const std::string asset = out.asset;
  const std::string taken = asset + " exists already; replace it (PUT) or upload under another name";
  out = validate(name, bytes, dir, obj_limits);
  if (out.result != upload_outcome::status::stored) return out;

  out.result = upload_outcome::status::failed;
  std::error_code ec;
  fs::create_directories(dir, ec);
  if (ec) {
    out.message = asset + ": cannot create the folder: " + ec.message();
    return out;
  }
  // Again now that the folders exist: one created meanwhile could be a symlink.
  auto real = resolve_under_root(root, root, asset);
  if (!real || real->parent_path() != dir) {
    out.result = upload_outcome::status::outside;
    out.message = real ? "\"" + asset + "\" leaves the levels folder" : real.message();
    return out;
  }
  if (fs::symlink_status(*real, ec).type() != fs::file_type::not_found) {
    out.result = upload_outcome::status::exists;
    out.message = taken;
    return out;
  }
  auto written = common::write_temporary(dir, std::string(name), bytes);
  if (!written) {
    out.message = asset + ": " + written.message();
    return out;
  }
  const fs::path tmp = *written;
  // link() fails when the name exists, so two uploads of one name cannot
  // overwrite each other (rename would).
  const int linked = ::link(tmp.c_str(), real->c_str());
  const int link_errno = errno;
  fs::remove(tmp, ec);
  if (linked != 0) {
    out.result = link_errno == EEXIST ? upload_outcome::status::exists : upload_outcome::status::failed;
    out.message = link_errno == EEXIST ? taken : asset + ": cannot store: " + common::errno_text(link_errno);
    return out;
  }
  // The new name must survive a crash as well as the bytes.
  common::sync_folder(dir);
  out.result = upload_outcome::status::stored;
  out.asset = asset;
  return out;
}

upload_outcome replace_upload(const fs::path& root, std::string_view name, const std::string& bytes,
                              const render::obj_limits& obj_limits) {
  fs::path dir, file;
  upload_outcome out = stored_place_of(root, name, dir, file);
  if (out.result != upload_outcome::status::failed) return out;
  const std::string asset = out.asset;
  out = validate(name, bytes, dir, obj_limits);
  if (out.result != upload_outcome::status::stored) return out;
  auto written = common::replace_file(dir, std::string(name), bytes);
  if (!written) {
    out.result = upload_outcome::status::failed;
    out.message = asset + ": " + written.message();
    return out;
  }
  out.asset = asset;
  return out;
}

upload_outcome delete_upload(const fs::path& root, std::string_view name) {
  fs::path dir, file;
  upload_outcome out = stored_place_of(root, name, dir, file);
  if (out.result != upload_outcome::status::failed) return out;
  std::error_code ec;
  if (!fs::remove(file, ec) || ec) {
    out.message = out.asset + ": cannot delete: " + (ec ? ec.message() : std::string("it is gone"));
    return out;
  }
  common::sync_folder(dir);
  out.result = upload_outcome::status::stored;
  return out;
}

}  // namespace roomcast::level
