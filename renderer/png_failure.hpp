#pragma once

#include <png.h>

#include <cstdio>

// libpng's error plumbing, shared by the PNG decoder here and the PNG encoder
// in codecs/: only their .cpp files include it, since it brings in png.h.
namespace roomcast::render {

// libpng's message lands here instead of on stderr, so that the caller can put
// it into its diagnostic.
struct png_failure {
  char message[200] = "unknown libpng error";
};

[[noreturn]] inline void on_png_error(png_structp png, png_const_charp message) {
  auto* failure = static_cast<png_failure*>(png_get_error_ptr(png));
  if (failure != nullptr) {
    std::snprintf(failure->message, sizeof failure->message, "%s", message != nullptr ? message : "");
  }
  png_longjmp(png, 1);
}

// Warnings (bad ancillary chunks, unknown sRGB profiles) do not stop a decode
// and a server's stderr is no place for them.
inline void on_png_warning(png_structp, png_const_charp) {}

}  // namespace roomcast::render
