#include "tools/render_tool.hpp"

#include <algorithm>
#include <cctype>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <optional>
#include <ostream>
#include <thread>

#include <CLI/CLI.hpp>

#include "codecs/image_encoders.hpp"
#include "level/scene_builder.hpp"
#include "renderer/rasterizer.hpp"
#include "renderer/shadow_maps.hpp"

namespace roomcast::tools {
namespace {

struct options {
  std::string level;
  std::string size = "1280x720";
  std::optional<std::string> camera;
  int frames = 1;
  std::optional<int> threads;
  std::string out;
  std::string root;
  bool no_sprites = false;
  bool shadows = false;     // draw with shadows whatever the level says
  bool no_shadows = false;  // draw without them whatever the level says
  bool stages = false;
  bool encode = false;
  std::optional<int> quality;
  bool no_coarse_depth = false;
};

// ROOMCAST_COARSE_DEPTH=0 turns the coarse depth test off, as --no-coarse-depth
// does: comparisons of the renderer with and without it are run that way.
bool coarse_depth_off_in_environment() {
  const char* v = std::getenv("ROOMCAST_COARSE_DEPTH");
  return v && std::strcmp(v, "0") == 0;
}

struct failure {
  std::string message;
};

std::vector<double> parse_numbers(const std::string& text, std::size_t count, const std::string& what) {
  std::vector<double> values;
  // Split by hand: getline would drop an empty part after a trailing comma.
  for (std::size_t start = 0;;) {
    const std::size_t comma = text.find(',', start);
    const std::string part = text.substr(start, comma == std::string::npos ? comma : comma - start);
    char* end = nullptr;
    const double v = std::strtod(part.c_str(), &end);
    if (part.empty() || *end != '\0' || !std::isfinite(v))
      throw failure{what + ": \"" + part + "\" is not a number"};
    values.push_back(v);
    if (comma == std::string::npos) break;
    start = comma + 1;
  }
  if (values.size() != count)
    throw failure{what + ": expected " + std::to_string(count) + " comma-separated numbers"};
  return values;
}

void parse_size(const std::string& text, int& w, int& h) {
  const auto x = text.find_first_of("xX");
  auto number = [&](const std::string& s) {
    char* end = nullptr;
    const long v = std::strtol(s.c_str(), &end, 10);
    if (s.empty() || *end != '\0' || v < 1 || v > 16384)
      throw failure{"--size: expected WxH with each side in 1..16384, got \"" + text + "\""};
    return int(v);
  };
  if (x == std::string::npos) throw failure{"--size: expected WxH, got \"" + text + "\""};
  w = number(text.substr(0, x));
  h = number(text.substr(x + 1));
}

std::string json_escape(const std::string& s) {
  std::string o;
  for (unsigned char c : s) {
    if (c == '"' || c == '\\') {
      o += '\\';
      o += char(c);
    } else if (c < 0x20) {
      char buf[8];
      std::snprintf(buf, sizeof buf, "\\u%04x", c);
      o += buf;
    } else {
      o += char(c);
    }
  }
  return o;
}

double ms_since(std::chrono::steady_clock::time_point t0) {
  return std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
}

// Refuses an --out the frames could not be written to, before they are drawn.
void check_output(const std::string& out) {
  if (out.empty()) return;
  const std::filesystem::path out_path(out);
  std::string ext = out_path.extension().string();
  std::transform(ext.begin(), ext.end(), ext.begin(), [](unsigned char c) { return char(std::tolower(c)); });
  if (ext != ".png" && ext != ".jpg" && ext != ".jpeg")
    throw failure{"--out: " + out + ": expected a .png, .jpg or .jpeg file"};
  std::error_code dir_ec;
  const auto dir = out_path.has_parent_path() ? out_path.parent_path() : std::filesystem::path(".");
  if (!std::filesystem::is_directory(dir, dir_ec)) throw failure{"--out: " + out + ": no such folder"};
}

struct loaded_level {
  level::built_scene built;
  double load_ms = 0;
};

// Opens the level (or bare OBJ) and builds its scene, as the server does;
// warnings go to `err`.
loaded_level load(const options& opt, std::ostream& err) {
  const auto t_load = std::chrono::steady_clock::now();
  std::error_code ec;
  const std::filesystem::path level_path = std::filesystem::absolute(opt.level, ec);
  if (ec || !std::filesystem::is_regular_file(level_path, ec)) throw failure{opt.level + ": no such file"};
  const std::filesystem::path root =
      opt.root.empty() ? level_path.parent_path() : std::filesystem::path(opt.root);
  level::asset_store assets(root);
  auto opened = level::open_level(level_path, assets);
  if (!opened) throw failure{opened.message()};
  for (const auto& w : opened->warnings) err << "roomcast-render: warning: " << w << "\n";
  auto built = level::build_scene(opened->level, opened->level_dir, assets);
  if (!built) throw failure{opt.level + ": " + built.message()};
  for (const auto& w : built->warnings) err << "roomcast-render: warning: " << w << "\n";
  if (opt.no_sprites) built->scene.sprites.clear();
  if (opt.shadows) built->scene.shadows = true;
  if (opt.no_shadows) built->scene.shadows = false;
  return {std::move(*built), ms_since(t_load)};
}

// The times of the timed frames, in ms, and what the last frame left.
struct timings {
  std::vector<double> frame, render, encode;
  std::vector<double> stage[4];  // vertex, setup, raster, shading (shadowed frames)
  render::frame_stats stats;
  std::size_t jpeg_bytes = 0;
  // The first (warm-up) frame's time and what building the shadow maps took
  // of it, and the maps' memory: the cost of a new scene snapshot.
  double first_ms = 0.0, first_build_ms = 0.0;
  std::size_t shadow_bytes = 0;
};

// Draws 3 untimed warm-up frames, then opt.frames timed ones into `frame`.
// With --encode a frame is what the server does per frame: render, then
// JPEG-encode on the same thread with the same encoder.
timings time_frames(const options& opt, const render::scene& scene, const render::camera& cam, int threads,
                    int quality, render::image& frame) {
  render::render_options render_options;
  render_options.coarse_depth = !opt.no_coarse_depth;
  render::render_context ctx(threads, render_options);
  render::jpeg_encoder jpeg;
  std::vector<std::uint8_t> encoded;
  auto encode = [&] {
    auto r = jpeg.encode(frame, quality, encoded);
    if (!r) throw failure{r.message()};
  };
  timings t;
  for (int i = 0; i < 3; ++i) {
    const auto t0 = std::chrono::steady_clock::now();
    const render::frame_stats stats = render::render_frame(scene, cam, {&frame, nullptr}, ctx);
    if (i == 0) {
      t.first_ms = ms_since(t0);
      t.first_build_ms = stats.shadow_build_ms;
    }
    if (opt.encode) encode();
  }
  if (scene.shadows && scene.shadow_data && scene.shadow_data->maps)
    t.shadow_bytes = scene.shadow_data->maps->bytes();
  t.frame.reserve(std::size_t(opt.frames));
  for (int i = 0; i < opt.frames; ++i) {
    const auto t0 = std::chrono::steady_clock::now();
    t.stats = render::render_frame(scene, cam, {&frame, nullptr}, ctx);
    if (opt.encode) {
      const auto t1 = std::chrono::steady_clock::now();
      encode();
      t.encode.push_back(ms_since(t1));
      t.render.push_back(std::chrono::duration<double, std::milli>(t1 - t0).count());
    }
    t.frame.push_back(ms_since(t0));
    t.stage[0].push_back(t.stats.vertex_ms);
    t.stage[1].push_back(t.stats.setup_ms);
    t.stage[2].push_back(t.stats.raster_ms);
    t.stage[3].push_back(t.stats.shade_ms);
  }
  t.jpeg_bytes = encoded.size();
  return t;
}

double median_of(std::vector<double>& v) {
  std::sort(v.begin(), v.end());
  return v.size() % 2 ? v[v.size() / 2] : 0.5 * (v[v.size() / 2 - 1] + v[v.size() / 2]);
}

// The JSON line of glref render's fields (and --encode's), and with --stages
// the stages' line on `err`.
void report(const options& opt, timings& t, int width, int height, int threads, int quality, double load_ms,
            std::ostream& out, std::ostream& err) {
  const double median = median_of(t.frame);
  const std::size_t n = t.frame.size();
  const std::size_t p90_rank = std::max<std::size_t>(1, std::size_t(std::ceil(0.9 * double(n))));
  const std::string name = "roomcast (" + std::to_string(threads) + (threads == 1 ? " thread)" : " threads)");
  std::string extra;
  if (opt.encode) {
    char buf[160];
    std::snprintf(buf, sizeof buf,
                  ",\"jpeg_quality\":%d,\"render_ms_median\":%.3f,\"encode_ms_median\":%.3f,"
                  "\"jpeg_bytes\":%zu",
                  quality, median_of(t.render), median_of(t.encode), t.jpeg_bytes);
    extra = buf;
  }
  char line[768];
  std::snprintf(line, sizeof line,
                "{\"renderer\":\"%s\",\"width\":%d,\"height\":%d,\"frames\":%d,\"triangles\":%llu,"
                "\"ms_median\":%.3f,\"ms_min\":%.3f,\"ms_p90\":%.3f,\"load_ms\":%.3f%s}",
                json_escape(name).c_str(), width, height, opt.frames,
                static_cast<unsigned long long>(t.stats.triangles_submitted), median, t.frame.front(),
                t.frame[p90_rank - 1], load_ms, extra.c_str());
  out << line << std::endl;
  if (opt.stages) {
    char stage_line[384];
    std::snprintf(stage_line, sizeof stage_line,
                  "{\"vertex_ms\":%.3f,\"setup_ms\":%.3f,\"raster_ms\":%.3f,\"shade_ms\":%.3f,"
                  "\"first_frame_ms\":%.3f,\"shadow_build_ms\":%.3f,\"shadow_map_bytes\":%zu,"
                  "\"triangles_drawn\":%llu,\"models_culled\":%u}",
                  median_of(t.stage[0]), median_of(t.stage[1]), median_of(t.stage[2]), median_of(t.stage[3]),
                  t.first_ms, t.first_build_ms, t.shadow_bytes,
                  static_cast<unsigned long long>(t.stats.triangles_drawn), t.stats.models_culled);
    err << stage_line << std::endl;
  }
}

int render(const options& opt, std::ostream& out, std::ostream& err) {
  int width = 0, height = 0;
  parse_size(opt.size, width, height);
  std::optional<render::camera> camera_override;
  if (opt.camera) {
    const auto v = parse_numbers(*opt.camera, 5, "--camera");
    camera_override = render::camera{{float(v[0]), float(v[1]), float(v[2])}, float(v[3]), float(v[4])};
  }
  const int threads = opt.threads.value_or(int(std::max(1u, std::thread::hardware_concurrency())));
  check_output(opt.out);

  loaded_level level = load(opt, err);
  const render::camera cam = camera_override.value_or(level.built.spawn);
  if (cam.pitch > 89.0f || cam.pitch < -89.0f)
    err << "roomcast-render: warning: camera pitch clamped to [-89, 89]\n";

  const int quality = opt.quality.value_or(opt.encode ? 75 : 90);
  render::image frame(width, height);
  timings t = time_frames(opt, level.built.scene, cam, threads, quality, frame);
  if (!opt.out.empty()) {
    auto written = render::write_image(opt.out, frame, quality);
    if (!written) throw failure{written.message()};
  }
  report(opt, t, width, height, threads, quality, level.load_ms, out, err);
  return 0;
}

}  // namespace

int run_render_tool(const std::vector<std::string>& args, std::ostream& out, std::ostream& err) {
  CLI::App app{"Renders a roomcast level (or a model, as the bare-model level) to an image and times it.",
               "roomcast-render"};
  options opt;
  app.add_option("level", opt.level, "level file (.json) or model (.obj, .glb, .gltf)")->required();
  app.add_option("--size", opt.size, "image size WxH (default 1280x720)");
  app.add_option("--camera", opt.camera, "camera x,y,z,yaw,pitch (replaces the level's spawn)");
  app.add_option("--frames", opt.frames, "timed frames, after 3 untimed warm-up frames")
      ->check(CLI::Range(1, 1000000));
  app.add_option("--threads", opt.threads, "render threads (0 or 1: the calling thread only)")
      ->check(CLI::Range(0, 1024));
  app.add_option("--out", opt.out, "write the last frame as .png or .jpg");
  app.add_option("--quality", opt.quality,
                 "JPEG quality for --out FILE.jpg and --encode (default 90; 75 with --encode)")
      ->check(CLI::Range(1, 100));
  app.add_option("--root", opt.root,
                 "levels root that asset paths may not leave (default: the level's folder)");
  app.add_flag("--no-sprites", opt.no_sprites, "leave sprites out (glref does not draw them)");
  auto* with =
      app.add_flag("--shadows", opt.shadows, "draw with shadows (as a level with \"shadows\": true)");
  app.add_flag("--no-shadows", opt.no_shadows, "draw without shadows, whatever the level says")
      ->excludes(with);
  app.add_flag("--stages", opt.stages, "also print the median time of each stage, as JSON on stderr");
  app.add_flag(
      "--encode", opt.encode,
      "time each frame with its JPEG encoding, as the server sends it (quality: --quality, default 75)");

  opt.no_coarse_depth = coarse_depth_off_in_environment();
  app.add_flag("--no-coarse-depth", opt.no_coarse_depth,
               "draw without the coarse depth test, to time it (as ROOMCAST_COARSE_DEPTH=0 does)");

  std::vector<std::string> reversed(args.rbegin(), args.rend());
  try {
    app.parse(reversed);
  } catch (const CLI::CallForHelp&) {
    out << app.help();
    return 0;
  } catch (const CLI::ParseError& e) {
    err << "roomcast-render: error: " << e.what() << "\n";
    return 2;
  }
  try {
    return render(opt, out, err);
  } catch (const failure& f) {
    err << "roomcast-render: error: " << f.message << "\n";
    return 2;
  } catch (const std::exception& e) {
    err << "roomcast-render: error: " << e.what() << "\n";
    return 2;
  }
}

}  // namespace roomcast::tools
