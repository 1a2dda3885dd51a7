#include "server/stream/video_stream.hpp"

#include <algorithm>

namespace roomcast::server {

result<bool> video_stream::encode(const render::image& rgba, bool keyframe, int bitrate_kbps,
                                  std::vector<std::uint8_t>& out) {
  if (!encoder_ || encoder_->settings().width != rgba.width || encoder_->settings().height != rgba.height) {
    encoder_.reset();
    render::video_settings s;
    s.width = rgba.width;
    s.height = rgba.height;
    s.bitrate_kbps = bitrate_kbps;
    auto made = render::make_video_encoder(render::video_codec::h264, s);
    if (!made) return made.err();
    encoder_ = std::move(*made);
    keyframe = true;
  }
  if (encoder_->settings().bitrate_kbps != bitrate_kbps) encoder_->set_bitrate(bitrate_kbps);
  render::rgba_to_yuv(rgba, yuv_);
  auto key = encoder_->encode(yuv_, keyframe, out);
  if (!key) encoder_.reset();
  return key;
}

int default_bitrate_kbps(int width, int height) {
  const double pixels = double(width) * double(height);
  // 3.8 Mbit/s at 720p: with the frame headers and the encoder's overshoot a
  // 720p60 stream stays under 4 Mbit/s on the wire.
  return std::max(300, int(3800.0 * pixels / (1280.0 * 720.0)));
}

}  // namespace roomcast::server
