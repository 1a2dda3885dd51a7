#include "codecs/image_encoders.hpp"

#include <png.h>
#include <turbojpeg.h>

#include <algorithm>
#include <cctype>
#include <csetjmp>
#include <string>

#include "renderer/image_io.hpp"
#include "renderer/png_failure.hpp"

namespace roomcast::render {

namespace {

// libpng reports errors by longjmp. write_png_rows, the one function here
// that calls setjmp, works only on plain C data reached through pointers that
// it never changes, and the vector it fills is constructed by its caller
// before the jump point, so a longjmp neither skips a destructor nor reads a
// clobbered local. The libpng structures are freed by the caller's guard.

// The encoded PNG being built, for png_set_write_fn.
struct png_sink {
  std::vector<std::uint8_t>* out = nullptr;
};

void write_to_sink(png_structp png, png_bytep data, png_size_t length) {
  auto* sink = static_cast<png_sink*>(png_get_io_ptr(png));
  // An exception must not unwind through libpng's C frames, so a failed
  // allocation becomes a libpng error once the catch block has finished.
  bool grown = true;
  try {
    sink->out->insert(sink->out->end(), data, data + length);
  } catch (...) {
    grown = false;
  }
  if (!grown) png_error(png, "out of memory");
}

void flush_sink(png_structp) {}

struct png_write_state {
  png_structp png = nullptr;
  png_infop info = nullptr;
  png_sink sink;
  png_failure failure;
};

bool write_png_rows(png_write_state* state, const image* img, png_bytep* rows, int compression) {
  png_structp png = state->png;
  png_infop info = state->info;
  if (setjmp(png_jmpbuf(png))) return false;
  png_set_write_fn(png, &state->sink, write_to_sink, flush_sink);
  png_set_IHDR(png, info, png_uint_32(img->width), png_uint_32(img->height), 8, PNG_COLOR_TYPE_RGB,
               PNG_INTERLACE_NONE, PNG_COMPRESSION_TYPE_DEFAULT, PNG_FILTER_TYPE_DEFAULT);
  png_set_compression_level(png, compression);
  // Adaptive filtering tries five filters a row; at the fast level the Sub
  // filter alone keeps most of the gain on rendered frames for a fifth of the work.
  if (compression <= 1) png_set_filter(png, PNG_FILTER_TYPE_BASE, PNG_FILTER_SUB);
  png_write_info(png, info);
  // The rows are RGBA; libpng drops the fourth byte of each pixel as it writes.
  png_set_filler(png, 0, PNG_FILLER_AFTER);
  png_write_image(png, rows);
  png_write_end(png, nullptr);
  return true;
}

std::string check_image(const image& img) {
  if (img.width <= 0 || img.height <= 0)
    return "the image is empty (" + std::to_string(img.width) + "x" + std::to_string(img.height) + ")";
  if (img.rgba.size() != img.pixel_count() * 4) {
    return "the image's pixel buffer holds " + std::to_string(img.rgba.size()) + " bytes, not " +
           std::to_string(img.pixel_count() * 4) + " for " + std::to_string(img.width) + "x" +
           std::to_string(img.height);
  }
  return {};
}

error named(const std::filesystem::path& path, const std::string& message) {
  return error{path.string() + ": " + message};
}

}  // namespace

result<std::vector<std::uint8_t>> encode_png(const image& img, int compression) {
  if (auto problem = check_image(img); !problem.empty()) return error{"PNG: " + problem};
  if (compression < 0 || compression > 9) {
    return error{"PNG: compression level " + std::to_string(compression) + " is not in 0..9"};
  }

  std::vector<std::uint8_t> out;
  std::vector<png_bytep> rows(std::size_t(img.height));
  for (int y = 0; y < img.height; ++y) rows[std::size_t(y)] = const_cast<png_bytep>(img.pixel(0, y));
  png_write_state state;
  state.sink.out = &out;
  state.png = png_create_write_struct(PNG_LIBPNG_VER_STRING, &state.failure, on_png_error, on_png_warning);
  state.info = state.png != nullptr ? png_create_info_struct(state.png) : nullptr;
  struct write_guard {
    png_write_state* s;
    ~write_guard() { png_destroy_write_struct(&s->png, &s->info); }
  } guard{&state};
  if (state.png == nullptr || state.info == nullptr) return error{"PNG: libpng initialisation failed"};

  if (!write_png_rows(&state, &img, rows.data(), compression)) {
    return error{std::string("PNG: encoding failed (") + state.failure.message + ")"};
  }
  return out;
}

jpeg_encoder::jpeg_encoder() : handle_(tjInitCompress()) {}

jpeg_encoder::~jpeg_encoder() {
  if (handle_ != nullptr) tjDestroy(handle_);
}

result<bool> jpeg_encoder::encode(const image& img, int quality, std::vector<std::uint8_t>& out) {
  if (handle_ == nullptr)
    return error{std::string("JPEG: TurboJPEG initialisation failed: ") + tjGetErrorStr2(nullptr)};
  if (auto problem = check_image(img); !problem.empty()) return error{"JPEG: " + problem};
  if (quality < 1 || quality > 100) {
    return error{"JPEG: quality " + std::to_string(quality) + " is not in 1..100"};
  }
  // Compressing into `out` at the worst-case size, with TurboJPEG told not to
  // reallocate, lets consecutive frames reuse one allocation.
  const unsigned long capacity = tjBufSize(img.width, img.height, TJSAMP_420);
  if (capacity == static_cast<unsigned long>(-1)) return error{"JPEG: the image is too large to encode"};
  out.resize(capacity);
  unsigned char* buffer = out.data();
  unsigned long size = capacity;
  if (tjCompress2(handle_, img.rgba.data(), img.width, img.width * 4, img.height, TJPF_RGBA, &buffer, &size,
                  TJSAMP_420, quality, TJFLAG_FASTDCT | TJFLAG_NOREALLOC) != 0) {
    out.clear();
    return error{std::string("JPEG: encoding failed: ") + tjGetErrorStr2(handle_)};
  }
  out.resize(size);
  return true;
}

result<bool> write_image(const std::filesystem::path& path, const image& img, int jpeg_quality) {
  std::string extension = path.extension().string();
  std::transform(extension.begin(), extension.end(), extension.begin(),
                 [](unsigned char c) { return char(std::tolower(c)); });
  if (extension == ".png") {
    // Files are written once and kept, so they get zlib's smaller default level.
    auto encoded = encode_png(img, 6);
    if (!encoded) return named(path, encoded.message());
    return write_file(path, *encoded);
  }
  if (extension == ".jpg" || extension == ".jpeg") {
    jpeg_encoder encoder;
    std::vector<std::uint8_t> encoded;
    auto done = encoder.encode(img, jpeg_quality, encoded);
    if (!done) return named(path, done.message());
    return write_file(path, encoded);
  }
  if (extension.empty()) return named(path, "no file extension (expected .png, .jpg or .jpeg)");
  return named(path,
               "unknown image extension '" + path.extension().string() + "' (expected .png, .jpg or .jpeg)");
}

}  // namespace roomcast::render
