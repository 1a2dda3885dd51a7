#pragma once

#include <cstdint>
#include <memory>
#include <span>
#include <string_view>
#include <vector>

#include "codecs/yuv.hpp"
#include "common/result.hpp"
#include "renderer/image.hpp"

namespace roomcast::render {

// The video codecs frames may be sent in (docs/protocol.md "Frame formats").
enum class video_codec { h264, vp8 };

// "h264" or "vp8".
std::string_view codec_name(video_codec c);

struct video_settings {
  int width = 1280;
  int height = 720;
  int bitrate_kbps = 4000;
  double fps = 60;
  // VP8's speed (4..16): higher is faster and worse.
  int vp8_cpu_used = 12;
};

// A low-latency encoder: one frame in, one out, no B-frames, no lookahead, a
// keyframe only when asked (the first frame is one). One thread; one encoder
// per stream, since each frame refers to the one before.
class video_encoder {
 public:
  virtual ~video_encoder() = default;
  // Encodes `picture` (of the settings' size) into `out`; true when it is a keyframe.
  virtual result<bool> encode(const yuv_picture& picture, bool keyframe, std::vector<std::uint8_t>& out) = 0;
  // The target bitrate from the next frame on.
  virtual void set_bitrate(int kbps) = 0;
  virtual const video_settings& settings() const = 0;
};

result<std::unique_ptr<video_encoder>> make_video_encoder(video_codec codec, const video_settings& settings);

// A decoder (tools and tests read streams back with it).
class video_decoder {
 public:
  virtual ~video_decoder() = default;
  // Decodes one frame; false when the decoder gave no picture for it.
  virtual result<bool> decode(std::span<const std::uint8_t> frame, yuv_picture& out) = 0;
};

result<std::unique_ptr<video_decoder>> make_video_decoder(video_codec codec);

// One codec's encoder and decoder (openh264_codec.cpp, vpx_codec.cpp).
result<std::unique_ptr<video_encoder>> make_openh264_encoder(const video_settings& settings);
result<std::unique_ptr<video_decoder>> make_openh264_decoder();
result<std::unique_ptr<video_encoder>> make_vp8_encoder(const video_settings& settings);
result<std::unique_ptr<video_decoder>> make_vp8_decoder();

}  // namespace roomcast::render
