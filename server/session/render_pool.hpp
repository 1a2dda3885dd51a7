#pragma once

#include <condition_variable>
#include <cstdint>
#include <deque>
#include <functional>
#include <memory>
#include <mutex>
#include <optional>
#include <string>
#include <thread>
#include <vector>

#include "codecs/image_encoders.hpp"
#include "common/result.hpp"
#include "level/picking.hpp"
#include "renderer/avatar.hpp"
#include "renderer/handles.hpp"
#include "renderer/image.hpp"
#include "renderer/outline.hpp"
#include "renderer/rasterizer.hpp"
#include "renderer/scene.hpp"
#include "server/session/metrics.hpp"
#include "server/session/protocol.hpp"
#include "server/stream/video_stream.hpp"

namespace roomcast::server {

// One frame to render: an immutable scene snapshot and a copy of the camera,
// so nothing it reads changes while it runs. Call sites build it with
// designated initializers (frame_job{.scene = ..., .camera = ...}), naming
// each field they set; the rest keep their defaults.
struct frame_job {
  std::shared_ptr<const render::scene> scene{};
  render::camera camera{};
  view_settings view{};
  std::uint32_t seq = 0;  // written into the frame header
  // With a pick point, the job renders the id buffer and reports what the
  // point shows (frame_result::picked) instead of encoding a frame.
  std::optional<std::pair<int, int>> pick{};
  // Objects to outline (selections), by their id in the frame's id buffer.
  std::vector<render::outline_mark> outlines{};
  // Other participants, drawn as avatars at their cameras (not in pick jobs).
  std::vector<render::avatar_mark> avatars{};
  // For an H.264 view: the client's stream, whether this frame must be a
  // keyframe, and the bitrate to encode at.
  std::shared_ptr<video_stream> video{};
  bool keyframe = false;
  int bitrate_kbps = 0;
  // The header carries the camera (version 2) for a client whose hello asked for it.
  bool header_camera = false;
  // Drawn over the scene, in frames and pick jobs alike, so a pick finds
  // what the frame showed: the editor's handles and the lights' markers.
  render::handle_set handles{};
  std::vector<render::light_marker> lights{};
  // Models and sprites left out of the frame (or the pick's id buffer), by
  // their id in the id buffer: those the client hides, and in a pick job the
  // frozen ones too (docs/protocol.md "Groups, hiding and freezing").
  std::vector<std::uint32_t> left_out{};
};

struct frame_result {
  // The whole binary message: header (frame number still 0) and image. Empty on failure.
  std::shared_ptr<std::vector<std::uint8_t>> message;
  std::string error;
  std::optional<level::pick_hit> picked;  // for a pick job: what the pick point shows
};

// The render threads, shared by every client. Jobs run in the order they
// came (FIFO); since each client has at most one job queued or running, the
// clients take turns. Each worker has its own render_context and JPEG encoder.
// Completion callbacks run on a worker thread: post to your own strand there.
class render_pool {
 public:
  using callback = std::function<void(frame_result)>;

  // `workers` frames at once, each using up to `threads_per_frame` threads.
  render_pool(int workers, int threads_per_frame, metrics& stats);
  ~render_pool();
  render_pool(const render_pool&) = delete;
  render_pool& operator=(const render_pool&) = delete;

  void submit(frame_job job, callback done);
  // Drops the jobs not yet started and joins the workers; idempotent.
  void stop();

  int workers() const { return int(threads_.size()); }

 private:
  struct queued {
    frame_job job;
    callback done;
  };
  // What one render thread keeps between jobs, so a frame allocates nothing new.
  struct worker {
    explicit worker(int threads_per_frame) : context(threads_per_frame) {}
    render::render_context context;
    render::jpeg_encoder jpeg;
    render::image color;
    std::vector<std::uint32_t> ids;
    std::vector<std::uint8_t> encoded;
  };
  void run_worker(int threads_per_frame);
  // Renders, then encodes and frames the image (or, for a pick job, reads
  // what lies under the point); the times go to the metrics.
  frame_result run_job(const frame_job& job, worker& w);
  void draw(const frame_job& job, worker& w);
  // True when the frame is a keyframe of a video stream.
  result<bool> encode(const frame_job& job, worker& w);

  metrics& stats_;
  std::mutex mutex_;
  std::condition_variable wake_;
  std::deque<queued> queue_;
  bool stopping_ = false;
  std::vector<std::thread> threads_;
};

}  // namespace roomcast::server
