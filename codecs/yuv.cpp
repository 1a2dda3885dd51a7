#include "codecs/yuv.hpp"

#include <libyuv/compare.h>
#include <libyuv/convert.h>
#include <libyuv/convert_argb.h>

namespace roomcast::render {

void yuv_picture::resize(int w, int h) {
  width = w;
  height = h;
  data.resize(std::size_t(w) * std::size_t(h) + 2 * std::size_t(w / 2) * std::size_t(h / 2));
}

// libyuv names formats by their order in a little-endian word: bytes R, G, B,
// A in memory are its "ABGR".
void rgba_to_yuv(const image& rgba, yuv_picture& out) {
  out.resize(rgba.width, rgba.height);
  const int half = rgba.width / 2;
  libyuv::ABGRToI420(rgba.rgba.data(), rgba.width * 4, out.y(), rgba.width, out.u(), half, out.v(), half,
                     rgba.width, rgba.height);
}

void yuv_to_rgba(const yuv_picture& yuv, image& out) {
  out.resize(yuv.width, yuv.height);
  const int half = yuv.width / 2;
  libyuv::I420ToABGR(yuv.y(), yuv.width, yuv.u(), half, yuv.v(), half, out.rgba.data(), yuv.width * 4,
                     yuv.width, yuv.height);
}

double yuv_ssim(const yuv_picture& a, const yuv_picture& b) {
  const int half = a.width / 2;
  return libyuv::I420Ssim(a.y(), a.width, a.u(), half, a.v(), half, b.y(), b.width, b.u(), half, b.v(), half,
                          a.width, a.height);
}

double yuv_psnr(const yuv_picture& a, const yuv_picture& b) {
  const int half = a.width / 2;
  return libyuv::I420Psnr(a.y(), a.width, a.u(), half, a.v(), half, b.y(), b.width, b.u(), half, b.v(), half,
                          a.width, a.height);
}

}  // namespace roomcast::render
