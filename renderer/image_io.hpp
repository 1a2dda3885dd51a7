#pragma once

#include <cstddef>
#include <cstdint>
#include <filesystem>
#include <span>
#include <vector>

#include "common/result.hpp"
#include "renderer/image.hpp"

namespace roomcast::render {

// Limits for decoding untrusted images (sprite textures, uploads).
struct image_limits {
  std::uint64_t max_bytes = 32ull << 20;  // the encoded file
  std::uint64_t max_pixels = 4096ull * 4096ull;
};

// PNG of any colour type and depth, expanded to 8-bit RGBA (grey, palette,
// tRNS and 16-bit are converted; no gamma is applied). Errors name the file.
result<image> read_png(const std::filesystem::path& path, const image_limits& limits = {});
result<image> decode_png(std::span<const std::uint8_t> bytes, const image_limits& limits = {});

// Decodes a JPEG to RGBA (tests and tools read frames back with it; model
// textures and uploads are JPEGs too). The encoders are in codecs/image_encoders.hpp.
result<image> decode_jpeg(std::span<const std::uint8_t> bytes, const image_limits& limits = {});

// Whether a file name ends in .png, .jpg or .jpeg (any case): the images
// read_image reads.
bool is_png_name(const std::filesystem::path& path);
bool is_jpeg_name(const std::filesystem::path& path);

// A PNG or a JPEG, chosen by the extension; anything else is an error.
result<image> read_image(const std::filesystem::path& path, const image_limits& limits = {});

// Reads or writes a whole file; errors name the file and the system's reason.
// read_file reads regular files only, of at most max_bytes
// (common::read_bounded).
result<std::vector<std::uint8_t>> read_file(const std::filesystem::path& path, std::uint64_t max_bytes);
result<bool> write_file(const std::filesystem::path& path, std::span<const std::uint8_t> bytes);

}  // namespace roomcast::render
