// roomcast: serves the level editor page and streams rendered frames over WebSocket.
#include <csignal>
#include <cstdint>
#include <cstdio>
#include <filesystem>
#include <iostream>
#include <string>
#include <thread>

#include <spdlog/sinks/stdout_color_sinks.h>
#include <spdlog/spdlog.h>
#include <CLI/CLI.hpp>

#include "server/server.hpp"

namespace {

using roomcast::server::server_options;

// What the command line sets besides server_options itself.
struct command_line {
  server_options options;
  std::string log_level = "info";
  bool no_state = false;
  bool no_video = false;
  bool full_size_under_load = false;
  int snapshot_every = 0;
};

// An option with a default shown in --help and a range it must fall in.
template <class T, class Bound>
void add_bounded(CLI::App& app, const std::string& name, T& value, const std::string& help, Bound lo,
                 Bound hi) {
  app.add_option(name, value, help)->capture_default_str()->check(CLI::Range(lo, hi));
}

void add_basic_options(CLI::App& app, command_line& c) {
  server_options& o = c.options;
  app.add_option("--host", o.host, "Address to listen on")->capture_default_str();
  app.add_option("--port", o.port, "Port (0 picks a free one)")->capture_default_str();
  app.add_option("--levels", o.levels_dir, "The levels folder")->capture_default_str();
  app.add_option("--level", o.level, "The level to open: <levels>/NAME.json")->capture_default_str();
  app.add_option("--web", o.web_dir, "The folder of the browser page")->capture_default_str();
  app.add_option("--threads", o.render_threads, "Render threads (0: every core)")->check(CLI::Range(0, 1024));
  app.add_option("--token", o.editor_token, "The first session's editor token (default: random)");
  app.add_option("--allow-origin", o.allowed_origins,
                 "A page origin, besides this server's own, that may open WebSocket sessions "
                 "(e.g. https://tools.example:8443); repeatable");
  app.add_option("--admin-token", o.admin_token, "The token that creates sessions (default: random)");
  app.add_option("--session", o.session, "The session's name")->capture_default_str();
  app.add_option("--node-id", o.node_id,
                 "This server's name among several behind one proxy, in welcome, /metrics and "
                 "/api/sessions: 1..64 of A-Z a-z 0-9 . _ - (default: the machine's host name)");
  app.add_option("--log-level", c.log_level, "trace, debug, info, warn, error or off")->capture_default_str();
  app.add_flag("--no-video", c.no_video, "Send JPEG frames to every client, also those that decode H.264");
  app.add_flag("--full-size-under-load", c.full_size_under_load,
               "Keep video frames at the view's size when the server cannot render them at the view's "
               "frame rate (default: half the width and height until it can)");
}

// HTTPS and the addresses links name (docs/deploy.md).
void add_network_options(CLI::App& app, server_options& o) {
  app.add_option("--tls-cert", o.tls_cert,
                 "A PEM certificate (its chain after it): the port then speaks HTTPS and WSS only; "
                 "SIGHUP reads it again");
  app.add_option("--tls-key", o.tls_key, "The PEM private key of --tls-cert");
  app.add_option("--public-url", o.public_url,
                 "The address people reach the server by, for every link and the Origin check "
                 "(e.g. https://levels.example.org behind a proxy); default: the address a request came to");
  app.add_option("--trusted-proxy", o.trusted_proxies,
                 "The IP address of a reverse proxy whose X-Forwarded-Proto and X-Forwarded-Host are "
                 "believed; repeatable");
}

void add_state_options(CLI::App& app, command_line& c) {
  app.add_option("--state-dir", c.options.state_dir,
                 "Where sessions keep their journals and snapshots, and are recovered from at start "
                 "(default: a folder \"state\" beside the levels folder)");
  app.add_flag("--no-state", c.no_state, "Keep edits in memory only: nothing is recovered after a restart");
  app.add_option("--redis", c.options.redis,
                 "Fleet mode: the Redis holding every session's state and op log (redis://HOST:PORT); "
                 "see docs/scale-out.md");
  add_bounded(app, "--redis-wait", c.options.redis_wait_seconds,
              "Seconds to wait at start for --redis to answer, trying again twice a second", 0, 3600);
  add_bounded(app, "--snapshot-every", c.snapshot_every, "Journal records between snapshots of a session", 1,
              100000000);
}

// The limits of docs/sessions.md "Limits".
void add_limit_options(CLI::App& app, server_options& o) {
  namespace srv = roomcast::server;
  using u64 = std::uint64_t;
  add_bounded(app, "--max-messages-per-second", o.messages_per_second,
              "Messages a client may send a second on average (twice that in a burst; acks are free)", 1.0,
              1e6);
  add_bounded(app, "--max-clients-per-session", o.max_clients_per_session,
              "Participants one session takes at most; more are refused (code full)", 1, 100000);
  add_bounded(app, "--max-sessions", o.max_sessions, "Sessions the server holds at most", 1, 10000);
  add_bounded(app, "--max-message-bytes", o.max_message_bytes,
              "A client text message's size at most; a larger one closes the connection with 1009",
              std::size_t(1024), std::size_t(16) << 20);
  add_bounded(app, "--max-view-width", o.max_view_width, "The widest view a client may ask for, in pixels",
              srv::min_view_width, srv::max_view_width);
  add_bounded(app, "--max-view-height", o.max_view_height, "The tallest view a client may ask for, in pixels",
              srv::min_view_height, srv::max_view_height);
  add_bounded(app, "--max-unacked-frames", o.max_unacked_frames,
              "Frames sent to a client before it must ack one, until its acks have measured the link", 1, 64);
  add_bounded(app, "--max-send-window", o.max_send_window,
              "The most frames in flight to a client, however long and fast its link", 1, 64);
  add_bounded(app, "--max-upload-bytes", o.max_upload_bytes,
              "An uploaded asset's size at most (POST /api/assets)", u64(1), u64(1) << 34);
  add_bounded(app, "--max-asset-triangles", o.max_asset_triangles, "Triangles one OBJ file may hold", u64(1),
              u64(1) << 32);
  add_bounded(app, "--max-level-triangles", o.max_level_triangles,
              "Triangles of every model of a level together; edits and loads beyond are refused", u64(1),
              u64(1) << 40);
}

// The options as the server takes them, once the command line is parsed.
server_options finish(command_line& c) {
  server_options& o = c.options;
  o.video = !c.no_video;
  o.half_size_under_load = !c.full_size_under_load;
  if (c.no_state) {
    o.state_dir.clear();
  } else if (o.state_dir.empty()) {
    std::filesystem::path levels = std::filesystem::absolute(o.levels_dir).lexically_normal();
    if (!levels.has_filename()) levels = levels.parent_path();  // "levels/"
    o.state_dir = levels.parent_path() / "state";
  }
  o.snapshot_every = std::size_t(c.snapshot_every);
  o.handle_signals = true;
  return o;
}

}  // namespace

int main(int argc, char** argv) {
  command_line c;
  c.options.port = 8080;
  c.options.levels_dir = ROOMCAST_DEFAULT_LEVELS;
  c.options.web_dir = ROOMCAST_DEFAULT_WEB;
  c.snapshot_every = int(c.options.snapshot_every);

  CLI::App app{"roomcast: a level editor server that renders and streams frames to a browser"};
  add_basic_options(app, c);
  add_network_options(app, c.options);
  add_state_options(app, c);
  add_limit_options(app, c.options);
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    // --help exits 0; bad arguments exit 2, as roomcast-render does.
    return app.exit(e) == 0 ? 0 : 2;
  }

  // stdout carries the four start lines that scripts read (listening, the
  // editor and viewer links, the admin token); logs go to stderr.
  spdlog::set_default_logger(spdlog::stderr_color_mt("roomcast"));
  spdlog::set_level(spdlog::level::from_str(c.log_level));
  // A write over the file size limit fails with EFBIG instead of ending the
  // process; the session that wrote turns its editing off.
  std::signal(SIGXFSZ, SIG_IGN);

  roomcast::server::server srv(finish(c));
  auto started = srv.start();
  if (!started) {
    std::cerr << "roomcast: " << started.message() << "\n";
    return 1;
  }
  // Links never name 0.0.0.0, which no browser can open: say which name they use.
  std::string where;
  if (srv.base_url() != srv.listen_url())
    where = c.options.public_url.empty()
                ? " (every address; the links name this machine as " + srv.link_host() +
                      ", and --public-url sets the name others should use)"
                : " (the links name --public-url)";
  std::cout << "roomcast listening on " << srv.listen_url() << where << "\n"
            << "editor link: " << srv.link(srv.editor_token()) << "\n"
            << "viewer link: " << srv.link(srv.viewer_token()) << "\n"
            << "admin token: " << srv.admin_token() << " (POST /api/sessions makes more sessions)"
            << std::endl;
  srv.wait();
  spdlog::info("stopped");
  return 0;
}
