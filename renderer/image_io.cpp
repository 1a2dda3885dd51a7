#include "renderer/image_io.hpp"

#include <png.h>
#include <turbojpeg.h>

#include <algorithm>
#include <cctype>
#include <cerrno>
#include <climits>
#include <csetjmp>
#include <cstdio>
#include <cstring>
#include <string>

#include "common/files.hpp"

namespace roomcast::render {

namespace {

// libpng reports errors by longjmp. Every function below that calls setjmp
// works only on plain C data reached through pointers that it never changes,
// and the C++ objects it fills (vectors, images) are constructed by its caller
// before the jump point, so a longjmp neither skips a destructor nor reads a
// clobbered local. The libpng structures are freed by the callers' guards.

std::string size_text(std::int64_t w, std::int64_t h) {
  return std::to_string(w) + "x" + std::to_string(h);
}

// libpng's message lands here instead of on stderr, so that the caller can put
// it into its diagnostic.
struct png_failure {
  char message[200] = "unknown libpng error";
};

[[noreturn]] void on_png_error(png_structp png, png_const_charp message) {
  auto* failure = static_cast<png_failure*>(png_get_error_ptr(png));
  if (failure != nullptr) {
    std::snprintf(failure->message, sizeof failure->message, "%s", message != nullptr ? message : "");
  }
  png_longjmp(png, 1);
}

// Warnings (bad ancillary chunks, unknown sRGB profiles) do not stop a decode
// and a server's stderr is no place for them.
void on_png_warning(png_structp, png_const_charp) {}

// The encoded bytes being read, for png_set_read_fn.
struct png_source {
  const std::uint8_t* data = nullptr;
  std::size_t size = 0;
  std::size_t offset = 0;
};

void read_from_source(png_structp png, png_bytep out, png_size_t length) {
  auto* source = static_cast<png_source*>(png_get_io_ptr(png));
  if (length > source->size - source->offset) png_error(png, "the data ends early (truncated PNG)");
  std::memcpy(out, source->data + source->offset, length);
  source->offset += length;
}

struct png_read_state {
  png_structp png = nullptr;
  png_infop info = nullptr;
  png_source source;
  png_failure failure;
};

// Reads the header and asks libpng for 8-bit RGBA output. Nothing large is
// allocated yet: row buffers come with png_read_update_info, after the caller
// has checked the size against its limits.
bool read_png_header(png_read_state* state, png_uint_32* width, png_uint_32* height) {
  png_structp png = state->png;
  png_infop info = state->info;
  if (setjmp(png_jmpbuf(png))) return false;
  png_set_read_fn(png, &state->source, read_from_source);
  png_read_info(png, info);
  *width = png_get_image_width(png, info);
  *height = png_get_image_height(png, info);
  const int color_type = png_get_color_type(png, info);
  const int bit_depth = png_get_bit_depth(png, info);
  const bool has_trns = png_get_valid(png, info, PNG_INFO_tRNS) != 0;
  if (color_type == PNG_COLOR_TYPE_PALETTE) png_set_palette_to_rgb(png);
  if (color_type == PNG_COLOR_TYPE_GRAY && bit_depth < 8) png_set_expand_gray_1_2_4_to_8(png);
  if (has_trns) png_set_tRNS_to_alpha(png);
  if (bit_depth == 16) png_set_scale_16(png);
  if (color_type == PNG_COLOR_TYPE_GRAY || color_type == PNG_COLOR_TYPE_GRAY_ALPHA) png_set_gray_to_rgb(png);
  if ((color_type & PNG_COLOR_MASK_ALPHA) == 0 && !has_trns) png_set_filler(png, 0xff, PNG_FILLER_AFTER);
  png_set_interlace_handling(png);
  return true;
}

bool read_png_rows(png_read_state* state, png_bytep* rows, png_uint_32 width) {
  png_structp png = state->png;
  png_infop info = state->info;
  if (setjmp(png_jmpbuf(png))) return false;
  png_read_update_info(png, info);
  if (png_get_bit_depth(png, info) != 8 || png_get_channels(png, info) != 4 ||
      png_get_rowbytes(png, info) != std::size_t(width) * 4) {
    png_error(png, "unexpected row layout after conversion to RGBA");
  }
  png_read_image(png, rows);
  png_read_end(png, nullptr);
  return true;
}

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
    return "the image is empty (" + size_text(img.width, img.height) + ")";
  if (img.rgba.size() != img.pixel_count() * 4) {
    return "the image's pixel buffer holds " + std::to_string(img.rgba.size()) + " bytes, not " +
           std::to_string(img.pixel_count() * 4) + " for " + size_text(img.width, img.height);
  }
  return {};
}

error named(const std::filesystem::path& path, const std::string& message) {
  return error{path.string() + ": " + message};
}

// Owns a TurboJPEG handle for the length of one call.
class tj_handle {
 public:
  explicit tj_handle(tjhandle h) : h_(h) {}
  ~tj_handle() {
    if (h_ != nullptr) tjDestroy(h_);
  }
  tj_handle(const tj_handle&) = delete;
  tj_handle& operator=(const tj_handle&) = delete;
  tjhandle get() const { return h_; }

 private:
  tjhandle h_;
};

}  // namespace

result<image> decode_png(std::span<const std::uint8_t> bytes, const image_limits& limits) {
  if (bytes.size() > limits.max_bytes) {
    return error{"PNG: the data is " + std::to_string(bytes.size()) + " bytes, more than the limit of " +
                 std::to_string(limits.max_bytes)};
  }
  if (bytes.size() < 8 || png_sig_cmp(bytes.data(), 0, 8) != 0) return error{"PNG: not a PNG file"};

  png_read_state state;
  state.source.data = bytes.data();
  state.source.size = bytes.size();
  state.png = png_create_read_struct(PNG_LIBPNG_VER_STRING, &state.failure, on_png_error, on_png_warning);
  state.info = state.png != nullptr ? png_create_info_struct(state.png) : nullptr;
  struct read_guard {
    png_read_state* s;
    ~read_guard() { png_destroy_read_struct(&s->png, &s->info, nullptr); }
  } guard{&state};
  if (state.png == nullptr || state.info == nullptr) return error{"PNG: libpng initialisation failed"};

  png_uint_32 width = 0;
  png_uint_32 height = 0;
  if (!read_png_header(&state, &width, &height)) {
    return error{std::string("PNG: invalid or truncated (") + state.failure.message + ")"};
  }
  const std::uint64_t pixels = std::uint64_t(width) * height;
  if (pixels > limits.max_pixels || width > INT_MAX / 4 || height > INT_MAX) {
    return error{"PNG: the image is " + size_text(width, height) + " (" + std::to_string(pixels) +
                 " pixels), more than the limit of " + std::to_string(limits.max_pixels) + " pixels"};
  }

  image img(static_cast<int>(width), static_cast<int>(height));
  std::vector<png_bytep> rows(height);
  for (png_uint_32 y = 0; y < height; ++y) rows[y] = img.pixel(0, int(y));
  if (!read_png_rows(&state, rows.data(), width)) {
    return error{std::string("PNG: invalid or truncated (") + state.failure.message + ")"};
  }
  return img;
}

result<image> read_png(const std::filesystem::path& path, const image_limits& limits) {
  auto bytes = read_file(path, limits.max_bytes);
  if (!bytes) return bytes.err();
  auto img = decode_png(*bytes, limits);
  if (!img) return named(path, img.message());
  return img;
}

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

// The header is untrusted input and must not choose the allocation's size unchecked.
result<image> decode_jpeg(std::span<const std::uint8_t> bytes, const image_limits& limits) {
  if (bytes.empty()) return error{"JPEG: the data is empty"};
  if (bytes.size() > limits.max_bytes) {
    return error{"JPEG: the data is " + std::to_string(bytes.size()) + " bytes, more than the limit of " +
                 std::to_string(limits.max_bytes)};
  }
  tj_handle handle(tjInitDecompress());
  if (handle.get() == nullptr) {
    return error{std::string("JPEG: TurboJPEG initialisation failed: ") + tjGetErrorStr2(nullptr)};
  }
  int width = 0;
  int height = 0;
  int subsampling = 0;
  int colorspace = 0;
  if (tjDecompressHeader3(handle.get(), bytes.data(), static_cast<unsigned long>(bytes.size()), &width,
                          &height, &subsampling, &colorspace) != 0) {
    return error{std::string("JPEG: invalid header: ") + tjGetErrorStr2(handle.get())};
  }
  const std::uint64_t pixels = std::uint64_t(width) * std::uint64_t(height);
  if (width <= 0 || height <= 0 || pixels > limits.max_pixels || width > INT_MAX / 4) {
    return error{"JPEG: the image is " + size_text(width, height) + ", more than the limit of " +
                 std::to_string(limits.max_pixels) + " pixels"};
  }
  image img(width, height);
  // A warning (such as a premature end of data) also fails the decode: a frame
  // read back with grey filler would pass for a real one.
  if (tjDecompress2(handle.get(), bytes.data(), static_cast<unsigned long>(bytes.size()), img.rgba.data(),
                    width, width * 4, height, TJPF_RGBA, TJFLAG_LIMITSCANS) != 0) {
    return error{std::string("JPEG: decoding failed: ") + tjGetErrorStr2(handle.get())};
  }
  return img;
}

namespace {
std::string lower_extension(const std::filesystem::path& path) {
  std::string ext = path.extension().string();
  for (char& c : ext) c = char(std::tolower(static_cast<unsigned char>(c)));
  return ext;
}
}  // namespace

bool is_png_name(const std::filesystem::path& path) {
  return lower_extension(path) == ".png";
}

bool is_jpeg_name(const std::filesystem::path& path) {
  const std::string ext = lower_extension(path);
  return ext == ".jpg" || ext == ".jpeg";
}

result<image> read_image(const std::filesystem::path& path, const image_limits& limits) {
  if (is_png_name(path)) return read_png(path, limits);
  if (!is_jpeg_name(path)) return named(path, "not a PNG or JPEG file (.png, .jpg or .jpeg)");
  auto bytes = read_file(path, limits.max_bytes);
  if (!bytes) return bytes.err();
  auto img = decode_jpeg(*bytes, limits);
  if (!img) return named(path, img.message());
  return img;
}

result<std::vector<std::uint8_t>> read_file(const std::filesystem::path& path, std::uint64_t max_bytes) {
  auto text = common::read_bounded(path, max_bytes);
  if (!text) return named(path, text.message());
  return std::vector<std::uint8_t>(text->begin(), text->end());
}

result<bool> write_file(const std::filesystem::path& path, std::span<const std::uint8_t> bytes) {
  std::FILE* file = std::fopen(path.c_str(), "wb");
  if (file == nullptr) return named(path, "cannot open for writing: " + common::errno_text(errno));
  const std::size_t written = bytes.empty() ? 0 : std::fwrite(bytes.data(), 1, bytes.size(), file);
  const int write_errno = errno;
  if (written != bytes.size()) {
    std::fclose(file);
    return named(path, "cannot write: " + common::errno_text(write_errno));
  }
  // Buffered data reaches the disk at fclose, so its failure (a full disk) counts.
  if (std::fclose(file) != 0) return named(path, "cannot write: " + common::errno_text(errno));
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
