#pragma once

#include <cstdint>
#include <filesystem>
#include <vector>

#include "common/result.hpp"
#include "renderer/image.hpp"

namespace roomcast::render {

// An 8-bit RGB PNG (alpha dropped), no gamma or colour-space chunk, as glref writes.
// `compression` is zlib's level: 1 is fast (frames), 6 is small (files).
result<std::vector<std::uint8_t>> encode_png(const image& img, int compression = 1);

// Baseline JPEG, 4:2:0, quality 1..100, through TurboJPEG. Holds a TurboJPEG
// handle: one encoder per thread; reuse it, since creating one costs.
class jpeg_encoder {
 public:
  jpeg_encoder();
  ~jpeg_encoder();
  jpeg_encoder(const jpeg_encoder&) = delete;
  jpeg_encoder& operator=(const jpeg_encoder&) = delete;

  // Encodes into `out` (resized to the JPEG's size; its capacity is reused).
  result<bool> encode(const image& img, int quality, std::vector<std::uint8_t>& out);

 private:
  void* handle_;
};

// Writes `img` as PNG or JPEG, chosen by the extension (.png, .jpg, .jpeg).
result<bool> write_image(const std::filesystem::path& path, const image& img, int jpeg_quality = 90);

}  // namespace roomcast::render
