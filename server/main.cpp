// roomcast: serves the level editor page and streams rendered frames over WebSocket.
#include <csignal>
#include <cstdio>
#include <filesystem>
#include <iostream>
#include <string>
#include <thread>

#include <spdlog/sinks/stdout_color_sinks.h>
#include <spdlog/spdlog.h>
#include <CLI/CLI.hpp>

#include "server/server.hpp"

int main(int argc, char** argv) {
  roomcast::server::server_options o;
  o.port = 8080;
  o.levels_dir = ROOMCAST_DEFAULT_LEVELS;
  o.web_dir = ROOMCAST_DEFAULT_WEB;
  std::string log_level = "info";
  bool no_state = false;
  int snapshot_every = int(o.snapshot_every);
  int journal_sync_ms = int(o.journal_sync.count());

  CLI::App app{"roomcast: a level editor server that renders and streams frames to a browser"};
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
  app.add_option("--max-messages-per-second", o.messages_per_second,
                 "Messages a client may send a second on average (twice that in a burst; acks are free)")
      ->capture_default_str()
      ->check(CLI::Range(1.0, 1e6));
  app.add_option("--max-clients-per-session", o.max_clients_per_session,
                 "Participants one session takes at most; more are refused (code full)")
      ->capture_default_str()
      ->check(CLI::Range(1, 100000));
  app.add_option("--max-sessions", o.max_sessions, "Sessions the server holds at most")
      ->capture_default_str()
      ->check(CLI::Range(1, 10000));
  app.add_option("--state-dir", o.state_dir,
                 "Where sessions keep their journals and snapshots, and are recovered from at start "
                 "(default: a folder \"state\" beside the levels folder)");
  app.add_flag("--no-state", no_state, "Keep edits in memory only: nothing is recovered after a restart");
  app.add_option("--snapshot-every", snapshot_every, "Journal records between snapshots of a session")
      ->capture_default_str()
      ->check(CLI::Range(1, 100000000));
  app.add_option("--journal-sync-ms", journal_sync_ms,
                 "Longest a journal record waits to be flushed to the disk (a killed server loses none; "
                 "this bounds what a power cut can)")
      ->capture_default_str()
      ->check(CLI::Range(1, 60000));
  app.add_option("--max-message-bytes", o.max_message_bytes,
                 "A client text message's size at most; a larger one closes the connection with 1009")
      ->capture_default_str()
      ->check(CLI::Range(std::size_t(1024), std::size_t(16) << 20));
  app.add_option("--max-view-width", o.max_view_width, "The widest view a client may ask for, in pixels")
      ->capture_default_str()
      ->check(CLI::Range(roomcast::server::min_view_width, roomcast::server::max_view_width));
  app.add_option("--max-view-height", o.max_view_height, "The tallest view a client may ask for, in pixels")
      ->capture_default_str()
      ->check(CLI::Range(roomcast::server::min_view_height, roomcast::server::max_view_height));
  app.add_option("--max-unacked-frames", o.max_unacked_frames,
                 "Frames sent to a client before it must ack one; then its newest frame waits")
      ->capture_default_str()
      ->check(CLI::Range(1, 64));
  app.add_option("--max-upload-bytes", o.max_upload_bytes, "An uploaded asset's size at most (POST /api/assets)")
      ->capture_default_str()
      ->check(CLI::Range(std::uint64_t(1), std::uint64_t(1) << 34));
  app.add_option("--max-asset-triangles", o.max_asset_triangles, "Triangles one OBJ file may hold")
      ->capture_default_str()
      ->check(CLI::Range(std::uint64_t(1), std::uint64_t(1) << 32));
  app.add_option("--max-level-triangles", o.max_level_triangles,
                 "Triangles of every model of a level together; edits and loads beyond are refused")
      ->capture_default_str()
      ->check(CLI::Range(std::uint64_t(1), std::uint64_t(1) << 40));
  app.add_option("--admin-token", o.admin_token, "The token that creates sessions (default: random)");
  app.add_option("--session", o.session, "The session's name")->capture_default_str();
  app.add_option("--log-level", log_level, "trace, debug, info, warn, error or off")->capture_default_str();
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    // --help exits 0; bad arguments exit 2, as roomcast-render does.
    return app.exit(e) == 0 ? 0 : 2;
  }

  // stdout carries the three start lines that scripts read; logs go to stderr.
  spdlog::set_default_logger(spdlog::stderr_color_mt("roomcast"));
  spdlog::set_level(spdlog::level::from_str(log_level));

  if (no_state)
    o.state_dir.clear();
  else if (o.state_dir.empty()) {
    std::filesystem::path levels = std::filesystem::absolute(o.levels_dir).lexically_normal();
    if (!levels.has_filename()) levels = levels.parent_path();  // "levels/"
    o.state_dir = levels.parent_path() / "state";
  }
  o.snapshot_every = std::size_t(snapshot_every);
  o.journal_sync = std::chrono::milliseconds(journal_sync_ms);
  // A write over the file size limit fails with EFBIG instead of ending the
  // process; the session that wrote turns its editing off.
  std::signal(SIGXFSZ, SIG_IGN);
  o.handle_signals = true;
  roomcast::server::server srv(o);
  auto started = srv.start();
  if (!started) {
    std::cerr << "roomcast: " << started.message() << "\n";
    return 1;
  }
  std::cout << "roomcast listening on " << srv.base_url() << "\n"
            << "editor link: " << srv.link(srv.editor_token()) << "\n"
            << "viewer link: " << srv.link(srv.viewer_token()) << "\n"
            << "admin token: " << srv.admin_token() << " (POST /api/sessions makes more sessions)"
            << std::endl;
  srv.wait();
  spdlog::info("stopped");
  return 0;
}
