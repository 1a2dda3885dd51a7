// roomcast-soak: many people in one session for a minute. A script-like tool, not a
// test: it starts the server, lets N walkers walk about and M editors edit at once,
// and reports the server's peak memory, the errors seen, the ops every client saw
// applied and every editor got confirmed, and every client's frames per second. It
// exits 1 when an invariant fails (a gap in a client's op_seq stream, clients that
// saw different ops, an edit left unanswered, an unexpected error or close, a server
// that died), 2 on bad arguments or a server that does not start.
//
// Walkers hold W and turn now and then (keys held for a while, or mouse looks), and
// turn back toward the middle of the level when they leave it, reading where they
// are from presence. Editors send random valid edits (models, lights, sprites of
// their own, the sun, the ambient light, undo, redo) at about --edit-rate a second.
// Every client acks every frame as it comes and keeps the stream of "applied". All
// clients share one thread and never decode a frame, so that the server has the
// CPU.

#include <cstdio>
#include <memory>
#include <string>
#include <thread>
#include <tuple>
#include <vector>

#include <CLI/CLI.hpp>
#include <boost/asio.hpp>

#include "bench/soak/soak_client.hpp"
#include "bench/soak/soak_report.hpp"
#include "bench/soak/soak_run.hpp"
#include "bench/support/bench_support.hpp"
#include "bench/support/server_process.hpp"
#include "bench/support/tool_options.hpp"

namespace roomcast::bench::soak {
namespace {

struct options {
  soak_config cfg;  // --format, --quality, --max-fps, --edit-rate and --seed go straight here
  server_options server;
  double seconds = 60;
  int walkers = 16;
  int editors = 4;
  std::string walker_role = "mixed";
  std::string size = "640x360";
  std::string json_file;
};

void add_options(CLI::App& app, options& o) {
  app.add_option("--seconds", o.seconds, "how long the soak runs (default 60)")
      ->check(CLI::Range(1.0, 86400.0));
  app.add_option("--walkers", o.walkers, "walking clients (default 16)")->check(CLI::Range(0, 256));
  app.add_option("--editors", o.editors, "editing clients (default 4)")->check(CLI::Range(0, 256));
  app.add_option("--walker-role", o.walker_role,
                 "token the walkers join with: viewer, editor, or mixed (every other one; default)")
      ->check(CLI::IsMember({"viewer", "editor", "mixed"}));
  app.add_option("--edit-rate", o.cfg.edit_rate, "edits a second each editor sends on average (default 20)")
      ->check(CLI::Range(0.1, 100.0));
  app.add_option("--size", o.size, "view size WxH (default 640x360)");
  add_view_options(app, o.cfg);
  app.add_option("--seed", o.cfg.seed, "seed of the walkers' and editors' choices (default 1)");
  add_server_options(app, o.server, "roomcast-soak");
  app.add_option("--json", o.json_file, "also append the JSON line to this file");
}

soak_config make_config(const options& o) {
  soak_config cfg = o.cfg;
  cfg.user_agent = "roomcast-soak";
  std::tie(cfg.width, cfg.height) = parse_size(o.size);
  return cfg;
}

// Walkers first, then editors; with --walker-role mixed every odd walker has the
// editor token.
client_list make_clients(const options& o, const soak_config& cfg, boost::asio::io_context& ioc,
                         soak_phase& phase) {
  client_list clients;
  for (int i = 0; i < o.walkers; ++i) {
    const bool editor_token = o.walker_role == "editor" || (o.walker_role == "mixed" && i % 2 == 1);
    clients.push_back(std::make_unique<soak_client>(ioc, cfg, phase, client_role::walker, i, editor_token));
  }
  for (int i = 0; i < o.editors; ++i)
    clients.push_back(std::make_unique<soak_client>(ioc, cfg, phase, client_role::editor, i, true));
  return clients;
}

int soak(const options& o) {
  if (o.walkers + o.editors == 0) throw failure{"no clients: --walkers and --editors are both 0"};
  soak_config cfg = make_config(o);
  const auto server =
      start_server(o.server, "roomcast-soak", {}, "build it or pass --server PATH", cfg.where);
  if (o.walker_role != "editor" && o.walkers > 0 && cfg.where.viewer_token.empty())
    throw failure{"the server printed no \"viewer link:\"; use --walker-role editor"};
  std::printf(
      "ws://%s:%s%s session %s; %d walkers (%s) + %d editors at ~%g edits/s each; view %dx%d %s q%d "
      "max_fps %d; %g s; %u cores\n",
      cfg.where.host.c_str(), cfg.where.port.c_str(), cfg.where.path.c_str(), cfg.where.session.c_str(),
      o.walkers,
      o.walker_role == "mixed" ? "every other one with the editor token" : (o.walker_role + " token").c_str(),
      o.editors, cfg.edit_rate, cfg.width, cfg.height, cfg.format.c_str(), cfg.quality, cfg.max_fps,
      o.seconds, std::thread::hardware_concurrency());
  std::fflush(stdout);

  boost::asio::io_context ioc;
  soak_phase phase;
  client_list clients = make_clients(o, cfg, ioc, phase);
  const soak_result r =
      run_soak(clients, ioc, phase, o.seconds, server->pid(), [&] { return server->running(); });
  return report({cfg, o.server.level, server->binary(), o.json_file}, r, clients, *server);
}

int run(int argc, char** argv) {
  options o;
  CLI::App app{
      "roomcast-soak: walkers and editors in one session; memory, errors, op streams, frames per second"};
  add_options(app, o);
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    return app.exit(e);
  }
  return run_tool("roomcast-soak", [&] { return soak(o); });
}

}  // namespace
}  // namespace roomcast::bench::soak

int main(int argc, char** argv) {
  return roomcast::bench::soak::run(argc, argv);
}
