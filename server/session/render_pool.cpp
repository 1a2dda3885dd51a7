#include "server/session/render_pool.hpp"

#include <algorithm>
#include <chrono>

#include "codecs/image_encoders.hpp"
#include "renderer/rasterizer.hpp"
#include "server/stream/frame_formats.hpp"
#include "server/stream/frame_header.hpp"

namespace roomcast::server {
namespace {

using clock = std::chrono::steady_clock;

std::uint32_t micros(clock::duration d) {
  return std::uint32_t(
      std::min<std::int64_t>(std::chrono::duration_cast<std::chrono::microseconds>(d).count(), 0xffffffffll));
}

}  // namespace

render_pool::render_pool(int workers, int threads_per_frame, metrics& stats) : stats_(stats) {
  workers = std::max(1, workers);
  for (int i = 0; i < workers; ++i)
    threads_.emplace_back([this, threads_per_frame] { run_worker(threads_per_frame); });
}

render_pool::~render_pool() {
  stop();
}

void render_pool::submit(frame_job job, callback done) {
  {
    std::lock_guard lock(mutex_);
    if (stopping_) return;
    queue_.push_back({std::move(job), std::move(done)});
  }
  wake_.notify_one();
}

void render_pool::stop() {
  std::deque<queued> dropped;
  {
    std::lock_guard lock(mutex_);
    stopping_ = true;
    dropped.swap(queue_);
  }
  wake_.notify_all();
  for (auto& t : threads_)
    if (t.joinable()) t.join();
  // The callbacks may hold the last reference to a client: released here, unlocked.
  dropped.clear();
}

void render_pool::run_worker(int threads_per_frame) {
  worker w(threads_per_frame);
  for (;;) {
    queued item;
    {
      std::unique_lock lock(mutex_);
      wake_.wait(lock, [&] { return stopping_ || !queue_.empty(); });
      if (stopping_) return;
      item = std::move(queue_.front());
      queue_.pop_front();
    }
    item.done(run_job(item.job, w));
  }
}

frame_result render_pool::run_job(const frame_job& job, worker& w) {
  const auto t0 = clock::now();
  draw(job, w);
  const auto t1 = clock::now();
  frame_result result;
  if (job.pick) {
    const auto [x, y] = *job.pick;
    const render::image& color = w.color;
    if (x >= 0 && y >= 0 && x < color.width && y < color.height && w.ids.size() == color.pixel_count()) {
      const std::uint32_t id = w.ids[std::size_t(y) * std::size_t(color.width) + std::size_t(x)];
      result.picked = level::pick(*job.scene, job.camera, color.width, color.height, x, y, id, job.handles);
    }
    return result;
  }
  auto encoded = encode(job, w);
  const auto t2 = clock::now();
  stats_.render_seconds.observe(std::chrono::duration<double>(t1 - t0).count());
  if (!encoded) {
    result.error = encoded.message();
    return result;
  }
  stats_.encode_seconds.observe(std::chrono::duration<double>(t2 - t1).count());
  frame_header h;
  h.seq = job.seq;
  h.width = std::uint16_t(w.color.width);
  h.height = std::uint16_t(w.color.height);
  h.format = job.view.format;
  h.render_us = micros(t1 - t0);
  h.encode_us = micros(t2 - t1);
  h.keyframe = *encoded;
  if (job.header_camera)
    h.camera = frame_camera{job.camera.position, job.camera.yaw, job.camera.pitch, job.scene->fov};
  const std::size_t header = header_bytes(h);
  auto message = std::make_shared<std::vector<std::uint8_t>>(header + w.encoded.size());
  write_frame_header(h, *message);
  std::copy(w.encoded.begin(), w.encoded.end(), message->begin() + std::ptrdiff_t(header));
  result.message = std::move(message);
  return result;
}

namespace {

// The models and sprites of `ids` not drawn. The instances keep their
// places, so a pick's id still names its index in the job's scene.
void leave_out(render::scene& s, const std::vector<std::uint32_t>& ids) {
  const auto out = [&](std::uint32_t id) { return std::find(ids.begin(), ids.end(), id) != ids.end(); };
  for (auto& m : s.models)
    if (out(m.id)) m.drawn = false;
  for (auto& sp : s.sprites)
    if (out(sp.id)) sp.drawn = false;
}

}  // namespace

void render_pool::draw(const frame_job& job, worker& w) {
  w.color.resize(job.view.width, job.view.height);
  const bool overlay = job.handles.kind != render::handle_kind::none || !job.lights.empty();
  const bool marked = overlay || (!job.pick && (!job.outlines.empty() || !job.avatars.empty()));
  const render::scene* scene = job.scene.get();
  render::scene with_avatars;
  std::vector<render::outline_mark> outlines = job.outlines;
  if ((!job.pick && !job.avatars.empty()) || !job.left_out.empty()) {
    // A copy of the instance lists (meshes are shared): a few microseconds.
    with_avatars = *job.scene;
    leave_out(with_avatars, job.left_out);
    if (!job.pick) render::add_avatars(with_avatars, job.avatars, outlines);
    scene = &with_avatars;
  }
  const render::frame_stats drawn =
      render::render_frame(*scene, job.camera, {&w.color, job.pick || marked ? &w.ids : nullptr}, w.context);
  // Past the ones the frame kept, the last kept stands for them (a bound
  // from above: they were made later).
  for (int i = 0; i < drawn.shadows_shown; ++i)
    stats_.shadow_lag_seconds.observe(
        drawn.shadows_shown_ms[std::min(i, render::maps_for_frame::shown_kept - 1)] / 1000.0);
  // Markers before outlines, so a selected light's marker is outlined too;
  // handles last, over everything.
  render::draw_light_markers(w.color, w.ids, job.camera, scene->fov, job.lights);
  if (marked && !job.pick) render::draw_outlines(w.color, w.ids, outlines);
  render::draw_handles(w.color, w.ids, job.camera, scene->fov, job.handles);
}

result<bool> render_pool::encode(const frame_job& job, worker& w) {
  const frame_encoding in{w.color, job.view, w.jpeg, job.video.get(), job.keyframe, job.bitrate_kbps};
  return spec_of(job.view.format).encode(in, w.encoded);
}

}  // namespace roomcast::server
