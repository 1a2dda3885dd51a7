#pragma once

#include <filesystem>
#include <functional>
#include <map>
#include <memory>
#include <mutex>
#include <optional>
#include <string>
#include <variant>
#include <vector>

#include "common/result.hpp"
#include "level/asset_upload.hpp"
#include "renderer/obj_loader.hpp"
#include "server/session/level_session.hpp"
#include "server/session/metrics.hpp"
#include "server/session/protocol.hpp"
#include "server/session/render_pool.hpp"
#include "server/session/tokens.hpp"

namespace roomcast::server {

// Why a session could not be made: an HTTP status and a protocol error code.
struct session_refusal {
  int status = 400;
  error_kind code = error_kind::invalid_argument;
  std::string message;
};

// What every connection shares: the admin token, the sessions by name, the
// render pool, the metrics and the web folder. The sessions change while the
// server runs (POST /api/sessions) and are guarded by a lock; the rest is
// set before the first connection is accepted and read-only after. Lives as
// long as the server.
struct server_state {
  explicit server_state(std::string admin) : admin_token(admin.empty() ? random_token() : std::move(admin)) {}

  metrics stats;
  const std::string admin_token;
  std::filesystem::path web_root;     // canonical; empty when there is no web folder
  std::filesystem::path levels_root;  // canonical: what /api lists and where uploads go
  view_settings default_view;
  std::vector<std::string> allowed_origins;  // besides the server's own (see origin_allowed)
  // The address people reach the server by ("https://levels.example.org",
  // no path), the base of every link; empty: the address a request came to.
  std::string public_url;
  // Peers whose X-Forwarded-Proto and X-Forwarded-Host are believed (a
  // reverse proxy in front), as addresses in their text form.
  std::vector<std::string> trusted_proxies;
  std::string node_id;               // this server's name in a fleet (server_options::node_id)
  double messages_per_second = 300;  // per client, on average (see client_session)
  // The server's limits on each client and on uploads (server_options has their defaults).
  std::size_t max_message_bytes = 64 * 1024;
  int max_view_width = roomcast::server::max_view_width;
  int max_view_height = roomcast::server::max_view_height;
  std::uint32_t max_unacked_frames = 2;
  std::uint32_t max_send_window = 16;  // the window's bound (send_window)
  bool video = true;                   // clients that decode H.264 get the video stream (off: --no-video)
  std::uint64_t max_upload_bytes = level::default_max_upload_bytes;
  render::obj_limits obj_limits;  // for uploaded OBJ files, as the asset store's
  std::unique_ptr<render_pool> renderer;
  // Makes and starts a session on a level (a name from GET /api/levels or an
  // OBJ asset); the name is the level's unless given. Set by the server.
  std::function<std::variant<std::shared_ptr<level_session>, session_refusal>(
      std::string level, std::optional<std::string> name)>
      create_session;

  // Fleet mode: every session of the fleet, as Redis has them (an error
  // when it cannot be read). Set by the server; empty when alone.
  struct shared_session {
    std::string name, editor_token, viewer_token;
    std::string owner;  // the node holding its lease; empty: none now
  };
  std::function<result<std::vector<shared_session>>()> fleet_sessions;
  // Fleet mode: opens here a session another node made (none: no such
  // session in the fleet either). Set by the server; empty when alone.
  std::function<std::shared_ptr<level_session>(const std::string& name)> open_shared_session;

  std::shared_ptr<level_session> find_session(const std::string& name) const {
    std::lock_guard lock(mutex_);
    const auto it = sessions_.find(name);
    return it == sessions_.end() ? nullptr : it->second;
  }
  // False when the name is taken.
  bool add_session(std::shared_ptr<level_session> s) {
    std::lock_guard lock(mutex_);
    return sessions_.emplace(s->name(), s).second;
  }
  std::vector<std::shared_ptr<level_session>> sessions() const {
    std::lock_guard lock(mutex_);
    std::vector<std::shared_ptr<level_session>> out;
    for (const auto& [name, s] : sessions_) out.push_back(s);
    return out;
  }
  void clear_sessions() {
    std::lock_guard lock(mutex_);
    sessions_.clear();
  }
  // The role a token gives in any session (uploads are open to every
  // session's editors); editor wins when several match.
  std::optional<participant_role> role_in_any_session(std::string_view token) const {
    std::optional<participant_role> role;
    for (const auto& s : sessions()) {
      const auto r = s->tokens().role_for(token);
      if (r == participant_role::editor) return r;
      if (r) role = r;
    }
    return role;
  }

 private:
  mutable std::mutex mutex_;
  std::map<std::string, std::shared_ptr<level_session>> sessions_;
};

}  // namespace roomcast::server
