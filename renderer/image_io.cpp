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
#include "renderer/png_failure.hpp"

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

}  // namespace roomcast::render
