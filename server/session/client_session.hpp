#pragma once

#include <chrono>
#include <cstdint>
#include <memory>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include <boost/asio/any_io_executor.hpp>
#include <boost/asio/steady_timer.hpp>

#include "server/session/camera_rig.hpp"
#include "server/session/format_pick.hpp"
#include "server/session/protocol.hpp"
#include "server/session/rate_control.hpp"
#include "server/session/scene_snapshot.hpp"
#include "server/session/send_window.hpp"
#include "server/session/server_state.hpp"
#include "server/session/session_client.hpp"
#include "server/session/video_stream.hpp"

namespace roomcast::server {

// What a client_session needs from its connection (websocket_session).
class client_link {
 public:
  virtual ~client_link() = default;
  virtual void send_text(std::shared_ptr<const std::string> text, bool replaceable = false) = 0;
  // A frame waits: start a write if none is running (it calls take_frame).
  virtual void frame_ready() = 0;
  // Ends the connection for `code` once the queued text messages are out.
  virtual void close(end_code code) = 0;
  // The connection object: keeps it alive in callbacks and joins sessions.
  virtual std::shared_ptr<session_client> self() = 0;
};

// One client's side of the protocol: joining, its camera and held keys, its
// view, and its frames (pacing, flow control, the newest-frame slot). Lives
// inside its websocket_session and runs on that connection's strand only.
class client_session {
 public:
  using clock = std::chrono::steady_clock;

  client_session(boost::asio::any_io_executor strand, client_link& link, server_state& state);

  void on_text(std::string_view text);
  void on_scene(std::shared_ptr<const scene_snapshot> scene);
  // The next frame to send, numbered, when one waits and the client's send
  // window has room; else null.
  std::shared_ptr<std::vector<std::uint8_t>> take_frame();
  // The frame take_frame gave is written (or the write failed).
  void frame_written();
  // The connection is gone: leave the session, stop the timers.
  void on_closed();

 private:
  struct frame_view {
    render::camera camera;
    view_settings view;
  };

  void handle(client_message&& m);
  void do_hello(hello_cmd&& h, std::optional<std::uint32_t> seq);
  void on_joined(level_session::joined j);
  void do_pick(const pick_cmd& p, std::optional<std::uint32_t> seq);
  void on_picked(const frame_result& r, const scene_snapshot& scene, std::optional<std::uint32_t> seq);
  // With handles on: the lights' markers and the handles at this client's selection.
  void add_overlay(frame_job& job) const;
  render::handle_set handles_of(const scene_snapshot& snap) const;
  void reply_error(error_kind kind, std::string message, std::optional<std::uint32_t> seq);
  // Refuses with an error, then ends the connection for `code`.
  void end(end_code code, error_kind kind, std::string message, std::optional<std::uint32_t> seq);
  // Why a width or height asked for is over the server's limit, or none.
  std::optional<std::string> over_view_limit(std::string_view type, std::optional<int> width,
                                             std::optional<int> height) const;
  bool behind() const { return window_.full(); }

  // Whether the view is the video stream, whose frames are never replaced or
  // dropped once encoded (each refers to the one before).
  static bool is_video(const view_settings& v) { return v.format == frame_format::h264; }
  std::optional<std::string> refuse_format(const view_cmd& v) const;

  void camera_changed();
  bool take_rate_token(std::optional<std::uint32_t> seq);
  void maybe_render();
  // `refresh`: the still view again, as one sharper keyframe (see maybe_refresh).
  void start_render(clock::time_point now, bool refresh = false);
  // Whether the one sharper frame of a still video view is due now; else
  // arranges to be called when it is.
  bool refresh_due(clock::time_point now);
  void on_rendered(frame_result r, frame_view v);
  void on_ack(std::uint32_t frame, std::chrono::milliseconds held, std::optional<std::uint32_t> seq);
  // H.264 or JPEG for a client that takes both and did not ask for one.
  void pick_format(clock::time_point now);
  // At most once a second: the "stream" message (window, RTT, rates).
  void report_stream(clock::time_point now);
  void schedule_wake(clock::time_point at);
  clock::duration frame_period() const;
  // The frame rate frames are rendered at most: the view's, or a share of it for video.
  double stream_fps() const;

  boost::asio::any_io_executor strand_;
  client_link& link_;
  server_state& state_;

  // Joining: a hello went to the session; messages after it wait for welcome.
  bool joining_ = false;
  bool joined_ = false;
  bool closed_ = false;
  std::vector<client_message> early_;
  std::shared_ptr<level_session> session_;
  std::string client_id_;
  participant_role role_ = participant_role::viewer;

  camera_rig rig_;
  view_settings view_;
  std::shared_ptr<const scene_snapshot> scene_;
  std::uint32_t last_input_seq_ = 0;
  std::uint64_t settled_revision_ = 0;  // of the collision world the camera last settled in

  // Frames: at most one rendering and one waiting (pending_) per client.
  bool dirty_ = false;
  bool rendering_ = false;
  bool picking_ = false;
  clock::time_point last_render_{};
  // The message rate limit: a token bucket refilled at messages_per_second.
  double rate_tokens_ = -1;  // negative: full, not yet used
  clock::time_point rate_at_{};
  clock::time_point last_rate_reply_{};
  std::uint64_t rate_dropped_ = 0;
  std::shared_ptr<std::vector<std::uint8_t>> pending_;
  frame_view pending_view_{};
  std::optional<frame_view> sent_view_;  // of the last frame sent, for picking
  bool frame_in_write_ = false;
  std::uint32_t frames_sent_ = 0;
  send_window window_;           // how many frames may be un-acked, from the acks
  rate_control rate_;            // the video bitrate, from what the window measures
  bool window_blocked_ = false;  // a frame waited for the window since the last rate update
  clock::time_point last_report_{};
  // The video stream: whether the client takes it (hello.formats), its
  // encoder, and whether the next frame must be a keyframe.
  bool takes_h264_ = false;
  bool header_camera_ = false;  // hello.frame_header 2: frames carry their camera
  render::handle_kind handles_ = render::handle_kind::none;  // the "handles" message
  std::shared_ptr<video_stream> video_;
  bool keyframe_wanted_ = true;
  // The server picks the format (format_pick) until the client asks for one.
  bool format_asked_ = false;
  format_pick format_pick_;
  double render_seconds_ = 0;  // smoothed, from start_render to on_rendered
  // When the view last changed, while the frame after a stop is owed: a
  // video view that stays still this long gets one sharper frame.
  std::optional<clock::time_point> refresh_at_;

  boost::asio::steady_timer wake_timer_;
  bool wake_armed_ = false;
  clock::time_point wake_at_{};
};

}  // namespace roomcast::server
