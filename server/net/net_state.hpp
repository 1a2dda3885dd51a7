#pragma once

#include <cstdint>
#include <filesystem>
#include <functional>
#include <memory>
#include <optional>
#include <string>
#include <variant>
#include <vector>

#include "common/result.hpp"
#include "level/asset_upload.hpp"
#include "renderer/obj_loader.hpp"
#include "server/session/protocol.hpp"
#include "server/session/server_state.hpp"
#include "server/session/thumbnails.hpp"
#include "server/session/tokens.hpp"

namespace roomcast::server {

// Why a session could not be made: the HTTP status the server chose for the
// failure and a protocol error code.
struct session_refusal {
  int status = 400;
  error_kind code = error_kind::invalid_argument;
  std::string message;
};

// What every connection shares: the session layer's state, the admin token,
// the web folder, the levels folder and the network's settings; lives as long
// as the server. Set before the first connection is accepted and read-only
// after (the sessions in `shared` change, under their own lock).
struct net_state {
  net_state(server_state& sessions, std::string admin)
      : shared(sessions), admin_token(admin.empty() ? random_token() : std::move(admin)) {}

  server_state& shared;  // the sessions, metrics, render pool and limits on each client
  const std::string admin_token;
  std::filesystem::path web_root;            // canonical; empty when there is no web folder
  std::filesystem::path levels_root;         // canonical: what /api lists and where uploads go
  std::vector<std::string> allowed_origins;  // besides the server's own (see origin_allowed)
  // The address people reach the server by ("https://levels.example.org",
  // no path), the base of every link; empty: the address a request came to.
  std::string public_url;
  // Peers whose X-Forwarded-Proto and X-Forwarded-Host are believed (a
  // reverse proxy in front), as addresses in their text form.
  std::vector<std::string> trusted_proxies;
  // The server's limits on a WebSocket message and on uploads (server_options has their defaults).
  std::size_t max_message_bytes = 64 * 1024;
  std::uint64_t max_upload_bytes = level::default_max_upload_bytes;
  render::obj_limits obj_limits;  // for uploaded OBJ files, as the asset store's
  // Makes and starts a session on a level (a name from GET /api/levels or an
  // OBJ asset); the name is the level's unless given. Set by the server.
  std::function<std::variant<std::shared_ptr<level_session>, session_refusal>(
      std::string level, std::optional<std::string> name)>
      create_session;

  // An uploaded file was replaced or deleted (its path under the levels
  // root): the asset store forgets it and every session of this node builds
  // its scene again, so everyone sees the new file. Set by the server.
  std::function<void(const std::filesystem::path& file)> asset_changed;
  // The asset browser's thumbnails (GET /api/assets/thumbnail); set by the server.
  thumbnails* thumbs = nullptr;

  // Fleet mode: every session of the fleet, as Redis has them (an error
  // when it cannot be read). Set by the server; empty when alone.
  struct shared_session {
    std::string name, editor_token, viewer_token;
    std::string owner;  // the node holding its lease; empty: none now
  };
  std::function<result<std::vector<shared_session>>()> fleet_sessions;
  // Fleet mode: runs `work` off the I/O threads, for a request that waits
  // on Redis (waits_on_fleet). Set by the server; empty when alone.
  std::function<void(std::function<void()> work)> off_io;
};

}  // namespace roomcast::server
