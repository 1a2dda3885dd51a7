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
#include "server/session/message_rate_limit.hpp"
#include "server/session/protocol.hpp"
#include "server/session/scene_snapshot.hpp"
#include "server/session/server_state.hpp"
#include "server/session/session_client.hpp"
#include "server/stream/client_stream.hpp"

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

// One client's side of the protocol, as a coordinator of small parts: the
// rate limit on its messages, joining its session, its camera and held keys
// (camera_rig), its stream of frames (client_stream), picks and the editor's
// handles. Lives inside its websocket_session and runs on that connection's
// strand only.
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
  // Where the client is in joining: a hello went to the session and messages
  // after it wait for welcome; once the connection is gone, it has left.
  enum class phase { before_hello, joining, joined, left };

  // The dispatch of client_session.cpp's message table: one role check, then
  // the command's handler. A handler returns true when the command may have
  // changed what the client sees (then its camera and frames are looked at).
  void handle(client_message&& m);
  bool on(hello_cmd& h, std::optional<std::uint32_t> seq);
  // The hello's session found (none: there is no such session): the role
  // checked, then the join.
  void join_session(std::shared_ptr<level_session> session, hello_cmd& h, std::optional<std::uint32_t> seq);
  bool on(key_cmd& k, std::optional<std::uint32_t> seq);
  bool on(keys_cmd& k, std::optional<std::uint32_t> seq);
  bool on(look_cmd& l, std::optional<std::uint32_t> seq);
  bool on(set_camera_cmd& c, std::optional<std::uint32_t> seq);
  bool on(mode_cmd& m, std::optional<std::uint32_t> seq);
  bool on(view_cmd& v, std::optional<std::uint32_t> seq);
  bool on(keyframe_cmd& k, std::optional<std::uint32_t> seq);
  bool on(ack_cmd& a, std::optional<std::uint32_t> seq);
  bool on(select_cmd& s, std::optional<std::uint32_t> seq);
  bool on(pick_cmd& p, std::optional<std::uint32_t> seq);
  bool on(regenerate_link_cmd& g, std::optional<std::uint32_t> seq);
  bool on(remove_participant_cmd& r, std::optional<std::uint32_t> seq);
  bool on(handles_cmd& h, std::optional<std::uint32_t> seq);
  bool on(edit_cmd& e, std::optional<std::uint32_t> seq);
  bool on(history_cmd& h, std::optional<std::uint32_t> seq);
  bool on(lock_cmd& l, std::optional<std::uint32_t> seq);
  bool on(unlock_cmd& u, std::optional<std::uint32_t> seq);
  bool on(hide_cmd& h, std::optional<std::uint32_t> seq);

  void on_joined(level_session::joined j);
  void on_picked(const frame_result& r, const scene_snapshot& scene, std::optional<std::uint32_t> seq);
  // With handles on: the lights' markers and the handles at this client's selection.
  void add_overlay(frame_job& job) const;
  // The frame's left_out: what this client hides, and for a pick what is frozen.
  std::vector<std::uint32_t> left_out(bool pick) const;
  render::handle_set handles_of(const scene_snapshot& snap) const;
  void reply_error(error_kind kind, std::string message, std::optional<std::uint32_t> seq);
  // Refuses with an error, then ends the connection for `code`.
  void end(end_code code, error_kind kind, std::string message, std::optional<std::uint32_t> seq);
  // Why a width or height asked for is over the server's limit, or none.
  std::optional<std::string> over_view_limit(std::string_view type, std::optional<int> width,
                                             std::optional<int> height) const;
  std::optional<std::string> refuse_format(const view_cmd& v) const;
  bool take_rate_token(std::optional<std::uint32_t> seq);

  void camera_changed();
  // Starts a frame when the stream says so; otherwise arranges to be called again.
  void maybe_render();
  // `refresh`: the still view again, as one sharper keyframe (client_stream).
  void start_render(clock::time_point now, bool refresh);
  void on_rendered(frame_result r);
  void schedule_wake(clock::time_point at);

  boost::asio::any_io_executor strand_;
  client_link& link_;
  server_state& state_;
  message_rate_limit rate_limit_;

  phase phase_ = phase::before_hello;
  bool closed_ = false;
  std::vector<client_message> early_;
  std::shared_ptr<level_session> session_;
  std::string client_id_;
  std::uint64_t connection_ = 0;  // the joined's, for leave
  participant_role role_ = participant_role::viewer;

  camera_rig rig_;
  std::shared_ptr<const scene_snapshot> scene_;
  std::uint32_t last_input_seq_ = 0;
  std::uint64_t settled_revision_ = 0;  // of the collision world the camera last settled in

  client_stream stream_;
  bool picking_ = false;                                     // a pick job is out: one at a time
  render::handle_kind handles_ = render::handle_kind::none;  // the "handles" message
  std::vector<std::string> hidden_;                          // the "hide" message

  boost::asio::steady_timer wake_timer_;
  bool wake_armed_ = false;
  clock::time_point wake_at_{};
};

}  // namespace roomcast::server
