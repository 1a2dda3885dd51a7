#include "server/stream/frame_formats.hpp"

#include <algorithm>
#include <array>
#include <utility>

namespace roomcast::server {
namespace {

result<bool> encode_jpeg(const frame_encoding& in, std::vector<std::uint8_t>& out) {
  auto jpeg = in.jpeg.encode(in.picture, in.view.quality, out);
  if (!jpeg) return jpeg.err();
  return false;
}

result<bool> encode_png(const frame_encoding& in, std::vector<std::uint8_t>& out) {
  auto png = render::encode_png(in.picture, 1);
  if (!png) return png.err();
  out = std::move(*png);
  return false;
}

result<bool> encode_h264(const frame_encoding& in, std::vector<std::uint8_t>& out) {
  if (!in.video) return error{"an H.264 frame without its stream"};
  return in.video->encode(in.picture, in.keyframe, in.bitrate_kbps, out);
}

constexpr std::array<frame_format_spec, 3> formats{{
    {frame_format::jpeg, "jpeg", false, encode_jpeg},
    {frame_format::png, "png", false, encode_png},
    {frame_format::h264, "h264", true, encode_h264},
}};

}  // namespace

std::span<const frame_format_spec> frame_formats() {
  return formats;
}

const frame_format_spec& spec_of(frame_format format) {
  const auto it = std::find_if(formats.begin(), formats.end(),
                               [&](const frame_format_spec& s) { return s.format == format; });
  return it == formats.end() ? formats.front() : *it;
}

bool is_video(const view_settings& v) {
  return spec_of(v.format).video;
}

const frame_format_spec* find_frame_format(std::string_view name) {
  const auto it = std::find_if(formats.begin(), formats.end(),
                               [&](const frame_format_spec& s) { return s.name == name; });
  return it == formats.end() ? nullptr : &*it;
}

}  // namespace roomcast::server
