#pragma once

#include <filesystem>
#include <map>
#include <memory>
#include <string>

#include "server/level_session.hpp"
#include "server/metrics.hpp"
#include "server/protocol.hpp"
#include "server/render_pool.hpp"
#include "server/tokens.hpp"

namespace roomcast::server {

// What every connection shares: the tokens, the sessions by name, the render
// pool, the metrics and the web folder. Built before the first connection is
// accepted and read-only after (the parts it points to are thread-safe), so
// it needs no lock. Lives as long as the server.
struct server_state {
  explicit server_state(std::string editor_token) : tokens(std::move(editor_token)) {}

  metrics stats;
  token_pair tokens;
  std::filesystem::path web_root;     // canonical; empty when there is no web folder
  std::filesystem::path levels_root;  // canonical: what /api lists and where uploads go
  view_settings default_view;
  std::map<std::string, std::shared_ptr<level_session>> sessions;
  std::unique_ptr<render_pool> renderer;

  std::shared_ptr<level_session> find_session(const std::string& name) const {
    const auto it = sessions.find(name);
    return it == sessions.end() ? nullptr : it->second;
  }
};

}  // namespace roomcast::server
