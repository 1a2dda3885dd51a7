#pragma once

#include <cstdint>
#include <functional>
#include <map>
#include <memory>
#include <mutex>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "server/session/level_session.hpp"
#include "server/session/metrics.hpp"
#include "server/session/protocol.hpp"
#include "server/session/render_pool.hpp"
#include "server/session/tokens.hpp"

namespace roomcast::server {

// What every client session shares of the server: the sessions by name, the
// render pool, the metrics and the limits on each client; lives as long as
// the server. It keeps its name, being the whole of the server a session
// sees; the network's settings (HTTP, origins, uploads) are the net layer's.
// The sessions change while the server runs (POST /api/sessions) and are
// guarded by a lock; the rest is set before the first connection is accepted
// and read-only after.
struct server_state {
  metrics stats;
  view_settings default_view;
  std::string node_id;               // this server's name in a fleet (server_options::node_id)
  double messages_per_second = 300;  // per client, on average (see client_session)
  // The server's limits on each client (server_options has their defaults).
  int max_view_width = roomcast::server::max_view_width;
  int max_view_height = roomcast::server::max_view_height;
  std::uint32_t max_unacked_frames = 2;
  std::uint32_t max_send_window = 16;  // the window's bound (send_window)
  bool half_size_under_load = true;    // see server_options
  bool video = true;                   // clients that decode H.264 get the video stream (off: --no-video)
  std::unique_ptr<render_pool> renderer;
  // Fleet mode: opens here a session another node made, off the calling
  // thread (it waits on Redis); `done` gets it, or none when the fleet has
  // no such session, on a thread of the server's. Set by the server; empty
  // when alone.
  std::function<void(const std::string& name, std::function<void(std::shared_ptr<level_session>)> done)>
      open_shared_session;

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
