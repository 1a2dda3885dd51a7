#pragma once

// How close the frames a client received are to a lossless render of the same
// camera: roomcast-latency --ssim keeps one client's frames (header version 2,
// which carries the camera each was rendered from) and, once the run is over,
// decodes them in order (OpenH264's decoder for the video stream, TurboJPEG or
// libpng otherwise), renders the level in process from each frame's camera
// with the server's renderer and compares the two with libyuv's SSIM over Y, U
// and V. Only sound for a level where nothing moves but the camera (sprites
// standing, no other client's avatar in view): the header does not carry
// where a walking sprite was.

#include <cstddef>
#include <cstdint>
#include <filesystem>
#include <vector>

#include "server/stream/frame_header.hpp"

namespace roomcast::bench {

struct kept_frame {
  server::frame_header header;
  std::vector<std::uint8_t> image;
  bool measured = false;  // received during the measured seconds
};

struct frame_quality {
  std::size_t frames = 0;  // compared
  double ssim_mean = 0, ssim_min = 0, psnr_mean = 0;
};

// Compares every `every`th measured frame of `frames` (all of a stream, in
// the order they came, from its first keyframe) with a render of
// `level_file`. Throws bench::failure when the level does not load, a frame
// has no camera or does not decode.
frame_quality measure_quality(const std::vector<kept_frame>& frames, const std::filesystem::path& level_file,
                              int every);

}  // namespace roomcast::bench
