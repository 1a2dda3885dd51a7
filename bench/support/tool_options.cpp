#include "bench/support/tool_options.hpp"

#include <unistd.h>

#include <chrono>
#include <cstdio>

#include "bench/support/bench_support.hpp"

#ifndef ROOMCAST_SOURCE_DIR
#define ROOMCAST_SOURCE_DIR "."
#endif

namespace roomcast::bench {

server_options::server_options() : levels(ROOMCAST_SOURCE_DIR "/levels"), web(ROOMCAST_SOURCE_DIR "/web") {}

void add_server_options(CLI::App& app, server_options& o, const std::string& tool) {
  app.add_option("--server", o.binary,
                 "roomcast binary to start (default: found beside this build, build/release, build/server)");
  app.add_option("--levels", o.levels, "levels folder for the started server")->capture_default_str();
  app.add_option("--level", o.level, "level to open (default \"default\")");
  app.add_option("--web", o.web, "web folder for the started server")->capture_default_str();
  app.add_option("--server-threads", o.threads, "--threads for the started server");
  app.add_option("--server-log", o.log,
                 "where the started server's output goes (default /tmp/" + tool + "-PID.log)");
}

void add_view_options(CLI::App& app, client_config& cfg) {
  app.add_option(
         "--format", cfg.format,
         "frame format: jpeg, png, h264, or auto (the hello lists h264 and jpeg and the view leaves the "
         "pick to the server) (default jpeg)")
      ->check(CLI::IsMember({"jpeg", "png", "h264", "auto"}));
  app.add_option("--quality", cfg.quality, "JPEG quality (default 75)")->check(CLI::Range(1, 100));
  app.add_option("--max-fps", cfg.max_fps, "max_fps asked in the view message (default 60)")
      ->check(CLI::Range(1, 120));
}

std::unique_ptr<server_process> start_server(const server_options& o, const std::string& tool,
                                             const std::vector<std::string>& extra, const std::string& hint,
                                             endpoint& where) {
  const std::string binary = o.binary.empty() ? find_server_binary(hint) : o.binary;
  std::vector<std::string> args{"--host", "127.0.0.1", "--port", "0",     "--levels",
                                o.levels, "--level",   o.level,  "--web", o.web};
  args.insert(args.end(), extra.begin(), extra.end());
  if (o.threads) args.insert(args.end(), {"--threads", std::to_string(*o.threads)});
  const std::string log = o.log.empty() ? "/tmp/" + tool + "-" + std::to_string(::getpid()) + ".log" : o.log;
  auto server = std::make_unique<server_process>(binary, args, log);
  where = server->wait_ready(std::chrono::seconds(30));
  if (where.port.empty() || where.port == "0")
    throw failure{"the server printed no port; its output:\n" + server->tail_of_log()};
  std::printf("%s: started %s (pid %d, log %s)\n", tool.c_str(), binary.c_str(), int(server->pid()),
              log.c_str());
  return server;
}

}  // namespace roomcast::bench
