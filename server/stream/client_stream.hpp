#pragma once

#include <chrono>
#include <cstdint>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "renderer/scene.hpp"
#include "server/stream/format_pick.hpp"
#include "server/stream/rate_control.hpp"
#include "server/stream/render_load.hpp"
#include "server/stream/send_window.hpp"
#include "server/stream/video_stream.hpp"
#include "server/stream/view_settings.hpp"

namespace roomcast::server {

// The camera and view a frame was rendered with: what a pick on it refers to.
struct frame_view {
  render::camera camera{};
  view_settings view{};
};

// What the stream asks of the render job of its next frame.
struct stream_frame {
  frame_view shown{};  // the view made even for video, halved on a slow link or under load
  // For video: the client's encoder, whether this frame is a keyframe, and its bitrate.
  std::shared_ptr<video_stream> video{};
  bool keyframe = false;
  int bitrate_kbps = 0;
  bool header_camera = false;  // the frame header carries the camera (version 2)
};

// One client's stream of frames, from "a new frame is wanted" to the acks:
// pacing (max_fps, the frame period), the send window, rate control and the
// half size (for the link, or for the server's load: render_load), the
// format pick, the video encoder's state and keyframes, the sharper frame
// after a still moment, and the newest-frame slot (at most one frame
// rendering and one waiting). It decides; its client_session renders, sends
// and keeps the timers. Every call says what time it is, so the whole of it
// runs in a test without sockets or a clock. Lives as long as its
// client_session, on that connection's strand.
class client_stream {
 public:
  using clock = std::chrono::steady_clock;

  // `initial_window` frames un-acked until the link is measured, `max_window`
  // at most; `half_under_load`: video frames halve while the server cannot
  // render them at the view's frame rate (render_load).
  client_stream(const view_settings& view, std::uint32_t initial_window, std::uint32_t max_window,
                bool half_under_load = true);

  // From hello: the size asked for, whether the client takes the video
  // stream (then it starts on video), whether its headers carry the camera.
  void start(std::optional<int> width, std::optional<int> height, bool takes_video, bool header_camera);
  bool takes_video() const { return takes_video_; }
  const view_settings& view() const { return view_; }
  // A "view" message's settings; `format_asked`: it names a format, which
  // stops the server's own pick for good.
  void set_view(const view_settings& next, bool format_asked);
  // A "keyframe" message: the client's decoder lost the stream.
  void keyframe_asked();
  // Something the view shows changed (camera, scene, handles): a new frame is wanted.
  void changed() { dirty_ = true; }

  enum class step {
    wait,     // nothing to render now
    render,   // the view changed: render it
    refresh,  // still: the one sharper frame of the still view
  };
  struct decision {
    step next = step::wait;
    std::optional<clock::time_point> wake;  // come back then
  };
  // Whether to start a frame now and, if not, when to ask again (acks and
  // written frames ask again by themselves).
  decision next(clock::time_point now);
  // Starts the frame `next` said to render, seen from `camera`.
  stream_frame begin_frame(clock::time_point now, const render::camera& camera, bool refresh);
  struct rendered_outcome {
    bool ready = false;     // a frame waits to be sent
    bool replaced = false;  // it replaced one that had not been sent
  };
  // The frame begin_frame started is rendered: its whole message, or null when it failed.
  rendered_outcome rendered(clock::time_point now, std::shared_ptr<std::vector<std::uint8_t>> message);

  // The next frame to send, numbered, when one waits and the window has room; else null.
  std::shared_ptr<std::vector<std::uint8_t>> take_frame(clock::time_point now);
  // The frame take_frame gave is written (or the write failed).
  void frame_written() { frame_in_write_ = false; }
  // Whether an ack of `frame` acks a frame in flight.
  bool covers(std::uint32_t frame) const { return window_.covers(frame); }
  struct ack_outcome {
    std::string error;          // the ack is refused (a frame never sent)
    std::string report;         // the "stream" message to send, at most once a second
    std::string format_change;  // why the server picked another format, when it did
    bool replaced = false;      // a stale frame that waited was dropped
  };
  ack_outcome acked(std::uint32_t frame, std::chrono::milliseconds held, clock::time_point now);

  // The view of the last frame sent (picks refer to it), none before the first.
  const std::optional<frame_view>& sent_view() const { return sent_view_; }
  // Longer for video while the link carries less than its floor bitrate (rate_control).
  clock::duration frame_period() const;

 private:
  // The frame rate frames are rendered at most: the view's, or a share of it for video.
  double stream_fps() const;
  // Whether the one sharper frame of a still video view is due now; else
  // when it will be, in `wake`.
  bool refresh_due(clock::time_point now, std::optional<clock::time_point>& wake) const;
  // The video's size, bitrate and keyframe for the frame begin_frame starts.
  void plan_video(stream_frame& f, bool refresh);
  // H.264 or JPEG for a client that takes both and did not ask for one.
  std::string pick_format(clock::time_point now);
  // The "stream" message (window, RTT, rates), or empty when one went out this second.
  std::string report(clock::time_point now);

  view_settings view_;
  bool dirty_ = false;  // the view changed since the last frame started
  bool takes_video_ = false;
  bool header_camera_ = false;
  bool format_asked_ = false;  // the client named a format: the pick is off

  // Pacing: when the last frame started, how long frames take, and (while
  // the frame after a change is owed) when a still video view gets one
  // sharper frame.
  clock::time_point last_render_{};
  double render_seconds_ = 0;  // smoothed, from begin_frame to rendered
  std::optional<clock::time_point> refresh_at_;

  // The newest-frame slot: the frame rendering (its view), the one waiting,
  // the one being written, and the view of the last one sent.
  std::optional<frame_view> in_render_;
  bool in_render_half_ = false;  // it renders at half the view's size
  std::shared_ptr<std::vector<std::uint8_t>> pending_;
  frame_view pending_view_{};
  bool frame_in_write_ = false;
  std::uint32_t frames_sent_ = 0;
  std::optional<frame_view> sent_view_;

  send_window window_;  // how many frames may be un-acked, from the acks
  rate_control rate_;   // the video bitrate, from what the window measures
  render_load load_;    // whether the server's load halves the frames
  bool half_under_load_ = true;
  bool window_blocked_ = false;  // a frame waited for the window since the last rate update
  clock::time_point last_report_{};
  format_pick format_pick_;
  std::shared_ptr<video_stream> video_;
  bool keyframe_wanted_ = true;
};

}  // namespace roomcast::server
