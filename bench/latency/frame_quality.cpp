#include "bench/latency/frame_quality.hpp"

#include <algorithm>
#include <memory>
#include <optional>
#include <string>

#include "bench/support/bench_support.hpp"
#include "codecs/video_codec.hpp"
#include "level/scene_builder.hpp"
#include "renderer/image_io.hpp"
#include "renderer/rasterizer.hpp"

namespace roomcast::bench {
namespace {

// The level as the server renders it.
render::scene load_scene(const std::filesystem::path& level_file) {
  level::asset_store assets(level_file.parent_path());
  auto opened = level::open_level(level_file, assets);
  if (!opened) throw failure{"--ssim-level " + level_file.string() + ": " + opened.message()};
  auto built = level::build_scene(opened->level, opened->level_dir, assets);
  if (!built) throw failure{"--ssim-level " + level_file.string() + ": " + built.message()};
  return std::move(built->scene);
}

// Turns each received frame into a picture, in order (a video frame needs
// the ones before it).
class frame_decoder {
 public:
  // False when a video frame gave no picture.
  bool decode(const kept_frame& f, render::yuv_picture& out) {
    if (f.header.format == server::frame_format::h264) {
      if (!video_) {
        auto made = render::make_video_decoder(render::video_codec::h264);
        if (!made) throw failure{made.message()};
        video_ = std::move(*made);
      }
      auto got = video_->decode(f.image, out);
      if (!got) throw failure{"frame " + std::to_string(f.header.frame) + ": " + got.message()};
      return *got;
    }
    auto picture = f.header.format == server::frame_format::png ? render::decode_png(f.image)
                                                                : render::decode_jpeg(f.image);
    if (!picture) throw failure{"frame " + std::to_string(f.header.frame) + ": " + picture.message()};
    render::rgba_to_yuv(*picture, out);
    return true;
  }

 private:
  std::unique_ptr<render::video_decoder> video_;
};

}  // namespace

frame_quality measure_quality(const std::vector<kept_frame>& frames, const std::filesystem::path& level_file,
                              int every) {
  render::scene scene = load_scene(level_file);
  render::render_context ctx(2);
  frame_decoder decoder;
  render::yuv_picture received, truth;
  std::optional<render::image> lossless;
  frame_quality q;
  q.ssim_min = 1;
  double ssim_sum = 0, psnr_sum = 0;
  std::size_t measured = 0;
  for (const auto& f : frames) {
    const bool picture = decoder.decode(f, received);
    if (!f.measured || measured++ % std::size_t(std::max(1, every)) != 0) continue;
    if (!picture) throw failure{"frame " + std::to_string(f.header.frame) + " gave no picture"};
    if (!f.header.camera) throw failure{"frame " + std::to_string(f.header.frame) + " carries no camera"};
    const server::frame_camera& c = *f.header.camera;
    scene.fov = c.fov;
    render::camera cam;
    cam.position = c.position;
    cam.yaw = c.yaw;
    cam.pitch = c.pitch;
    // The decoded picture's size: an H.264 view is cut to even dimensions.
    if (!lossless || lossless->width != received.width || lossless->height != received.height)
      lossless.emplace(received.width, received.height);
    render::render_frame(scene, cam, {&*lossless, nullptr}, ctx);
    render::rgba_to_yuv(*lossless, truth);
    const double ssim = render::yuv_ssim(truth, received);
    ssim_sum += ssim;
    psnr_sum += render::yuv_psnr(truth, received);
    q.ssim_min = std::min(q.ssim_min, ssim);
    ++q.frames;
  }
  if (q.frames) {
    q.ssim_mean = ssim_sum / double(q.frames);
    q.psnr_mean = psnr_sum / double(q.frames);
  } else {
    q.ssim_min = 0;
  }
  return q;
}

}  // namespace roomcast::bench
