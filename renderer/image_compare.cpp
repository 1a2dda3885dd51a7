#include "renderer/image_compare.hpp"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstdlib>
#include <string>

namespace roomcast::render {

namespace {

std::string size_text(const image& img) {
  return std::to_string(img.width) + "x" + std::to_string(img.height);
}

bool well_formed(const image& img) {
  return img.width >= 0 && img.height >= 0 && img.rgba.size() == img.pixel_count() * 4;
}

// The largest of the R, G and B differences of one pixel, as glref measures it.
int largest_difference(const std::uint8_t* a, const std::uint8_t* b) {
  int m = 0;
  for (int c = 0; c < 3; ++c) m = std::max(m, std::abs(int(a[c]) - int(b[c])));
  return m;
}

}  // namespace

result<image_difference> compare_images(const image& a, const image& b) {
  if (a.width != b.width || a.height != b.height) {
    return error{"compare: sizes differ (" + size_text(a) + " vs " + size_text(b) + ")"};
  }
  if (!well_formed(a) || !well_formed(b)) {
    return error{"compare: an image's pixel buffer does not match its size " + size_text(a)};
  }
  const std::size_t npx = a.pixel_count();
  double sum_sq = 0;
  double sum_abs = 0;
  int max_abs = 0;
  std::size_t over16 = 0;
  for (std::size_t p = 0; p < npx; ++p) {
    const std::uint8_t* pa = &a.rgba[4 * p];
    const std::uint8_t* pb = &b.rgba[4 * p];
    int m = 0;
    for (int c = 0; c < 3; ++c) {
      const int e = std::abs(int(pa[c]) - int(pb[c]));
      sum_sq += double(e) * e;
      sum_abs += e;
      m = std::max(m, e);
    }
    max_abs = std::max(max_abs, m);
    if (m > 16) ++over16;
  }
  // The same formulas as glref compare, so the numbers match its JSON.
  image_difference d;
  const double nval = double(npx) * 3.0;
  if (sum_sq > 0 && nval > 0) d.psnr_db = std::min(99.0, 10.0 * std::log10(255.0 * 255.0 / (sum_sq / nval)));
  d.max_abs = max_abs;
  d.mean_abs = nval > 0 ? sum_abs / nval : 0.0;
  d.pct_pixels_over_16 = npx ? 100.0 * double(over16) / double(npx) : 0.0;
  return d;
}

image difference_image(const image& a, const image& b) {
  // There is no pixel-for-pixel picture of images of different sizes; an empty
  // image says so without inventing an alignment.
  if (a.width != b.width || a.height != b.height || !well_formed(a) || !well_formed(b)) return image{};
  image d(a.width, a.height);
  const std::size_t npx = a.pixel_count();
  for (std::size_t p = 0; p < npx; ++p) {
    const std::uint8_t* pa = &a.rgba[4 * p];
    const int m = largest_difference(pa, &b.rgba[4 * p]);
    std::uint8_t* o = &d.rgba[4 * p];
    // Equal pixels keep a dim picture of A for orientation; differences up to
    // 16 are shades of red, larger ones yellow turning white.
    if (m == 0) {
      const auto g = std::uint8_t((299 * pa[0] + 587 * pa[1] + 114 * pa[2]) / 4000);
      o[0] = o[1] = o[2] = g;
    } else if (m <= 16) {
      o[0] = std::uint8_t(128 + 7 * m);
      o[1] = 0;
      o[2] = 0;
    } else {
      o[0] = 255;
      o[1] = 255;
      o[2] = std::uint8_t(std::min(255, m));
    }
    o[3] = 255;
  }
  return d;
}

}  // namespace roomcast::render
