#pragma once

#include <cstdint>
#include <memory>
#include <vector>

#include "codecs/video_codec.hpp"
#include "common/result.hpp"
#include "renderer/image.hpp"

namespace roomcast::server {

// One client's H.264 stream: its encoder and I420 buffer. Frames of a
// client render one at a time, so only the render thread running the
// client's job touches it (the render pool's queue orders the handovers).
class video_stream {
 public:
  // Encodes the next frame into `out`; true when it is a keyframe. A keyframe
  // comes when asked, first, after a change of size and after a failure
  // (the encoder is made anew then, so the stream starts over).
  result<bool> encode(const render::image& rgba, bool keyframe, int bitrate_kbps,
                      std::vector<std::uint8_t>& out);

 private:
  std::unique_ptr<render::video_encoder> encoder_;
  render::yuv_picture yuv_;
};

// The bitrate a stream starts at for a view size: 4 Mbit/s at 1280x720, in
// proportion to the pixels, at least 300 kbit/s.
int default_bitrate_kbps(int width, int height);

}  // namespace roomcast::server
