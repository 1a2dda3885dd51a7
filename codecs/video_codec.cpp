#include "codecs/video_codec.hpp"

namespace roomcast::render {

std::string_view codec_name(video_codec c) {
  return c == video_codec::h264 ? "h264" : "vp8";
}

result<std::unique_ptr<video_encoder>> make_video_encoder(video_codec codec, const video_settings& settings) {
  if (settings.width < 16 || settings.height < 16 || settings.width % 2 || settings.height % 2)
    return error{"video: the picture must be at least 16x16 with an even width and height, not " +
                 std::to_string(settings.width) + "x" + std::to_string(settings.height)};
  return codec == video_codec::h264 ? make_openh264_encoder(settings) : make_vp8_encoder(settings);
}

result<std::unique_ptr<video_decoder>> make_video_decoder(video_codec codec) {
  return codec == video_codec::h264 ? make_openh264_decoder() : make_vp8_decoder();
}

}  // namespace roomcast::render
