// roomcast-bench-encode: the video encoders against JPEG on frames from the
// real renderer. Renders the default level along a scripted walk (forward
// through the hall, then a turn), converts each frame to I420 and encodes it
// with OpenH264 and with libvpx VP8 at a target bitrate, one thread each, and
// with TurboJPEG at the server's quality; decodes every frame back and
// compares it with the source. Prints one markdown row per encoder: encode ms
// p50/p99 (wall clock), the encoding thread's CPU ms p50 (what a loaded
// machine does not inflate much: time the thread waited for a core is not
// in it), kB per frame, Mbit/s at 60 fps, mean and minimum SSIM, mean PSNR;
// then the RGBA to I420 conversion a video frame needs before its encode.
//
//   build/release/bench/roomcast-bench-encode [--frames 300] [--size 1280x720]
//       [--kbps 4000] [--vp8-cpu-used 12] [--level levels/default.json]

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <ctime>
#include <filesystem>
#include <memory>
#include <string>
#include <vector>

#include <CLI/CLI.hpp>

#include "bench/stream/walk_path.hpp"
#include "bench/support/bench_support.hpp"
#include "codecs/image_encoders.hpp"
#include "codecs/video_codec.hpp"
#include "level/scene_builder.hpp"
#include "renderer/image_io.hpp"
#include "renderer/rasterizer.hpp"

namespace {

namespace fs = std::filesystem;
using namespace roomcast;
using bench::clock_type;

struct tally {
  std::string name;
  std::vector<double> ms, cpu_ms, bytes, ssim, psnr;
  int keyframes = 0;
};

void print_row(tally& t, double fps) {
  std::sort(t.ms.begin(), t.ms.end());
  std::sort(t.cpu_ms.begin(), t.cpu_ms.end());
  double bytes = 0, ssim = 0, psnr = 0, min_ssim = 1;
  for (std::size_t i = 0; i < t.bytes.size(); ++i) {
    bytes += t.bytes[i];
    ssim += t.ssim[i];
    psnr += t.psnr[i];
    min_ssim = std::min(min_ssim, t.ssim[i]);
  }
  const double n = double(t.bytes.size());
  std::printf("| %s | %.2f | %.2f | %.2f | %.1f | %.2f | %.4f | %.4f | %.1f | %d |\n", t.name.c_str(),
              bench::percentile(t.ms, 0.5), bench::percentile(t.ms, 0.99), bench::percentile(t.cpu_ms, 0.5),
              bytes / n / 1000.0, bytes / n * 8.0 * fps / 1e6, ssim / n, min_ssim, psnr / n, t.keyframes);
}

double ms_since(clock_type::time_point t0) {
  return std::chrono::duration<double, std::milli>(clock_type::now() - t0).count();
}

// The calling thread's CPU time so far, in ms.
double thread_cpu_ms() {
  timespec ts{};
  clock_gettime(CLOCK_THREAD_CPUTIME_ID, &ts);
  return double(ts.tv_sec) * 1e3 + double(ts.tv_nsec) / 1e6;
}

struct video_run {
  tally t;
  std::unique_ptr<render::video_encoder> enc;
  std::unique_ptr<render::video_decoder> dec;
  std::vector<std::uint8_t> bits;
  render::yuv_picture back;
};

video_run make_run(render::video_codec codec, const render::video_settings& s) {
  auto enc = render::make_video_encoder(codec, s);
  if (!enc) throw bench::failure{enc.message()};
  auto dec = render::make_video_decoder(codec);
  if (!dec) throw bench::failure{dec.message()};
  video_run r;
  r.t.name = std::string(render::codec_name(codec));
  r.enc = std::move(*enc);
  r.dec = std::move(*dec);
  return r;
}

void encode_video(video_run& r, const render::yuv_picture& source, bool first) {
  const auto t0 = clock_type::now();
  const double cpu0 = thread_cpu_ms();
  auto key = r.enc->encode(source, first, r.bits);
  r.t.cpu_ms.push_back(thread_cpu_ms() - cpu0);
  r.t.ms.push_back(ms_since(t0));
  if (!key) throw bench::failure{key.message()};
  r.t.keyframes += *key ? 1 : 0;
  r.t.bytes.push_back(double(r.bits.size()));
  auto got = r.dec->decode(r.bits, r.back);
  if (!got || !*got) throw bench::failure{r.t.name + ": a frame did not decode back"};
  r.t.ssim.push_back(render::yuv_ssim(source, r.back));
  r.t.psnr.push_back(render::yuv_psnr(source, r.back));
}

int run(int argc, char** argv) {
  CLI::App app{"roomcast-bench-encode"};
  int frames = 300, kbps = 4000, cpu_used = 12, quality = 75;
  std::string size = "1280x720";
  fs::path level_file = fs::path(ROOMCAST_SOURCE_DIR) / "levels" / "default.json";
  app.add_option("--frames", frames)->check(CLI::Range(1, 10000));
  app.add_option("--size", size);
  app.add_option("--kbps", kbps, "the video encoders' target bitrate")->check(CLI::Range(100, 100000));
  app.add_option("--vp8-cpu-used", cpu_used)->check(CLI::Range(-16, 16));
  app.add_option("--quality", quality, "JPEG quality")->check(CLI::Range(1, 100));
  app.add_option("--level", level_file);
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    return app.exit(e);
  }
  const auto [w, h] = bench::parse_size(size);
  const double fps = 60;

  level::asset_store assets(level_file.parent_path());
  auto opened = level::open_level(level_file, assets);
  if (!opened) throw bench::failure{opened.message()};
  auto built = level::build_scene(opened->level, opened->level_dir, assets);
  if (!built) throw bench::failure{built.message()};

  render::video_settings s{w, h, kbps, fps, cpu_used};
  video_run h264 = make_run(render::video_codec::h264, s);
  video_run vp8 = make_run(render::video_codec::vp8, s);
  tally jpeg{"jpeg q" + std::to_string(quality), {}, {}, {}, {}, {}, 0};
  render::jpeg_encoder jpeg_enc;
  std::vector<std::uint8_t> jpeg_bits;
  render::yuv_picture jpeg_back;

  render::render_context ctx(2);
  render::image frame(w, h);
  render::yuv_picture source;
  std::vector<double> convert_ms, convert_cpu_ms;  // RGBA to I420, which a video frame needs first
  for (int i = 0; i < frames; ++i) {
    render::render_frame(built->scene, bench::walk_camera(built->spawn, i, fps), {&frame, nullptr}, ctx);
    const auto c0 = clock_type::now();
    const double convert_cpu0 = thread_cpu_ms();
    render::rgba_to_yuv(frame, source);
    convert_cpu_ms.push_back(thread_cpu_ms() - convert_cpu0);
    convert_ms.push_back(ms_since(c0));
    encode_video(h264, source, i == 0);
    encode_video(vp8, source, i == 0);
    const auto t0 = clock_type::now();
    const double cpu0 = thread_cpu_ms();
    if (auto ok = jpeg_enc.encode(frame, quality, jpeg_bits); !ok) throw bench::failure{ok.message()};
    jpeg.cpu_ms.push_back(thread_cpu_ms() - cpu0);
    jpeg.ms.push_back(ms_since(t0));
    jpeg.bytes.push_back(double(jpeg_bits.size()));
    auto decoded = render::decode_jpeg(jpeg_bits);
    if (!decoded) throw bench::failure{decoded.message()};
    render::rgba_to_yuv(*decoded, jpeg_back);
    jpeg.ssim.push_back(render::yuv_ssim(source, jpeg_back));
    jpeg.psnr.push_back(render::yuv_psnr(source, jpeg_back));
  }
  std::printf("%d frames at %dx%d along the walk, video at %d kbit/s, VP8 cpu-used %d\n\n", frames, w, h,
              kbps, cpu_used);
  std::printf(
      "| encoder | encode ms p50 | p99 | CPU ms p50 | kB/frame | Mbit/s at 60 fps | SSIM mean | SSIM min | "
      "PSNR dB | keyframes |\n|---|---:|---:|---:|---:|---:|---:|---:|---:|---:|\n");
  print_row(h264.t, fps);
  print_row(vp8.t, fps);
  print_row(jpeg, fps);
  std::sort(convert_ms.begin(), convert_ms.end());
  std::sort(convert_cpu_ms.begin(), convert_cpu_ms.end());
  std::printf("\nRGBA to I420 before each video frame (libyuv): p50 %.2f ms, CPU %.2f ms\n",
              bench::percentile(convert_ms, 0.5), bench::percentile(convert_cpu_ms, 0.5));
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  return bench::run_tool("roomcast-bench-encode", [&] { return run(argc, argv); });
}
