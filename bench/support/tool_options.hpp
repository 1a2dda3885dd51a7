#pragma once

// The command-line options the load tools share: the server they start, and the
// view their clients ask for.

#include <memory>
#include <optional>
#include <string>
#include <vector>

#include <CLI/CLI.hpp>

#include "bench/support/server_process.hpp"
#include "bench/support/ws_client.hpp"

namespace roomcast::bench {

// The server a tool starts: --server, --levels, --level, --web, --server-threads,
// --server-log.
struct server_options {
  std::string binary;  // "": found beside this build, in build/release or build/server
  std::string levels;  // the repository's levels/ by default
  std::string level = "default";
  std::string web;  // the repository's web/ by default
  std::optional<int> threads;
  std::string log;  // "": /tmp/TOOL-PID.log

  server_options();
};

void add_server_options(CLI::App& app, server_options& o, const std::string& tool);
// --format, --quality, --max-fps: what the clients' view message asks.
void add_view_options(CLI::App& app, client_config& cfg);

// Starts the server of `o` on loopback (port 0: it picks a free one and prints
// it) with `extra` arguments besides, waits for its links into `where`, and says
// on stdout what it started. `hint` ends the message when no binary is found.
std::unique_ptr<server_process> start_server(const server_options& o, const std::string& tool,
                                             const std::vector<std::string>& extra, const std::string& hint,
                                             endpoint& where);

}  // namespace roomcast::bench
