#pragma once

#include <cstdint>
#include <optional>
#include <string>
#include <string_view>
#include <variant>
#include <vector>

#include <boost/json/object.hpp>

#include "level/level.hpp"
#include "renderer/handles.hpp"
#include "server/session/tokens.hpp"
#include "server/stream/view_settings.hpp"

namespace roomcast::server {

// The client messages of docs/protocol.md, parsed into typed commands. Parsing never
// throws: any text gives either a command or a protocol error naming the field.

// Limits of docs/protocol.md "Camera and input" and of this server.
inline constexpr int min_view_width = 16, max_view_width = 3840;
inline constexpr int min_view_height = 16, max_view_height = 2160;
inline constexpr int max_max_fps = 120;
inline constexpr double max_coordinate = 1e6;       // metres; beyond is refused as a position
inline constexpr std::int64_t max_held_ms = 60000;  // ack.held_ms: a minute at most
inline constexpr double max_angle = 1e6;            // degrees; beyond is refused as yaw, pitch or a delta
inline constexpr std::size_t max_name_bytes = 64;
inline constexpr std::size_t max_id_bytes = 64;
inline constexpr std::size_t max_key_code_bytes = 64;
inline constexpr std::size_t max_keys_held = 32;
inline constexpr std::size_t max_token_bytes = 256;

struct hello_cmd {
  int protocol = 1;
  std::string session;
  std::string token;
  std::string name;
  std::optional<int> width, height;
  std::string resume;       // from an earlier welcome: come back as that participant
  bool takes_h264 = false;  // hello.formats lists "h264": the client decodes the video stream
  int frame_header = 1;     // the newest frame header version the client reads
};
struct key_cmd {
  std::string code;
  bool down = false;
};
struct keys_cmd {
  std::vector<std::string> down;
};
struct look_cmd {
  double dyaw = 0, dpitch = 0;
};
struct set_camera_cmd {
  std::optional<level::vec3> position;
  std::optional<double> yaw, pitch;
};
// Walking or flying (docs/protocol.md "Walking and flying").
struct mode_cmd {
  bool fly = false;
};
struct view_cmd {
  std::optional<int> width, height, quality, max_fps;
  std::optional<frame_format> format;
};
struct ack_cmd {
  std::uint32_t frame = 0;
  // How long the client held the frame between receiving it and acking it
  // (decoding and drawing): taken off the round trip, so that a client slow
  // to decode is not taken for a slow link.
  std::uint32_t held_ms = 0;
};
struct select_cmd {
  std::optional<std::string> id;  // none: clear the selection
  std::vector<std::string> ids;   // everything to select ("ids", or "id" alone), id first
};
// Edit locks (docs/protocol.md "Edit locks"): the objects to take, or to
// release (none: all the sender holds). At most max_lock_ids, no repeats.
inline constexpr std::size_t max_lock_ids = 1000;
struct lock_cmd {
  std::vector<std::string> ids;
};
struct unlock_cmd {
  std::optional<std::vector<std::string>> ids;
};
struct pick_cmd {
  int x = 0, y = 0;
};
// An editor asks for a new token of `role` (docs/sessions.md).
struct regenerate_link_cmd {
  participant_role role = participant_role::viewer;
};
// An editor ends someone else's connection; their resume token dies with it.
struct remove_participant_cmd {
  std::string id;
};
// After a decode error: make the next frame of the video stream a keyframe.
struct keyframe_cmd {};
// Which handles the client's frames show at its selection (docs/protocol.md "Handles").
struct handles_cmd {
  render::handle_kind kind = render::handle_kind::none;
};
// A page of the session's history (docs/protocol.md "History"): entries
// older than op `before` (none: from the newest), at most `limit`.
inline constexpr std::int64_t max_history_limit = 100;
struct history_cmd {
  std::optional<std::uint64_t> before;
  std::size_t limit = 20;
};
// The objects this client's frames leave out (docs/protocol.md "Groups,
// hiding and freezing"): the whole set, at most max_lock_ids.
struct hide_cmd {
  std::vector<std::string> ids;
};
struct edit_cmd {
  boost::json::object op;  // the whole message, checked by the level model
};

using command =
    std::variant<hello_cmd, key_cmd, keys_cmd, look_cmd, set_camera_cmd, view_cmd, ack_cmd, select_cmd,
                 pick_cmd, edit_cmd, regenerate_link_cmd, keyframe_cmd, mode_cmd, handles_cmd, lock_cmd,
                 unlock_cmd, remove_participant_cmd, history_cmd, hide_cmd>;

struct client_message {
  std::optional<std::uint32_t> seq;
  command cmd;
};

enum class error_kind {
  bad_json,
  unknown_type,
  not_joined,
  unauthorized,
  forbidden,
  not_found,
  invalid_argument,
  too_large,
  rate_limited,
  asset_error,
  conflict,     // an undo or redo of an object someone else has changed since
  internal,     // the server could not do it (a level file could not be written)
  duplicate,    // an edit whose seq was already handled (a retry after a reconnect)
  full,         // a session or the server holds as many as its limit allows
  read_only,    // editing is off: the session's state could not be written to disk
  locked,       // another editor holds an edit lock on an object the message would change
  unavailable,  // fleet mode: the shared state (Redis) or the session's owner cannot be reached now
  exists,       // a save as the name of another level, without "overwrite": true
  compacted,    // a restore to an op before the history's base (a snapshot, a load, a restart)
};
std::string_view to_string(error_kind kind);

// Why the server ends a connection (docs/sessions.md, "How a connection
// ends"). Its name (to_string) is the close frame's reason, so a client
// switches on it and never on words; the network layer picks the WebSocket
// close code for each.
enum class end_code {
  unauthorized,      // hello's token is not one of the session's
  link_regenerated,  // an editor regenerated the link this client joined with
  full,              // the session holds as many participants as its limit allows
  too_large,         // a message over the server's max_message_bytes
  stopping,          // the server is stopping
  removed,           // an editor removed this participant from the session
  replaced,          // the participant resumed on a newer connection
};
std::string_view to_string(end_code code);

// A message the server refuses, answered with {"type":"error"}.
struct protocol_error {
  error_kind kind = error_kind::bad_json;
  std::string message;
  std::optional<std::uint32_t> seq;  // the refused message's seq when it could be read
};

using parse_result = std::variant<client_message, protocol_error>;

// One client text message. Unknown fields are ignored; a null field is absent.
parse_result parse_client_message(std::string_view text);

// Applies the fields a view command carries; validation already happened.
view_settings apply(view_settings view, const view_cmd& cmd);

}  // namespace roomcast::server
