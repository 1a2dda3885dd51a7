#pragma once

// Where the server the load tools talk to is: the one they start (a child process
// whose output gives its port and tokens) or one named by a ws:// URL.

#include <sys/types.h>

#include <chrono>
#include <condition_variable>
#include <mutex>
#include <optional>
#include <string>
#include <thread>
#include <vector>

namespace roomcast::bench {

struct endpoint {
  std::string host = "127.0.0.1";
  std::string port;
  std::string path = "/ws";
  std::string session = "lobby";
  std::string token;
  std::string viewer_token;
};

// Accepts ws://HOST:PORT[/PATH]; a path of "/" or none means /ws.
endpoint parse_ws_url(const std::string& url);
std::string percent_decode(const std::string& s);
// The value of `name` in the query string or fragment of `link`, decoded; "" if absent.
std::string query_param(const std::string& link, const std::string& name);

// The roomcast binary: the one of the same build tree as this tool, then
// build/release, then build/server. `hint` ends the message when none exists.
std::string find_server_binary(const std::string& hint);

// The server a tool started: a child process whose stdout is read for the links
// and then copied to the log, with stderr going straight to the log. It lives
// until the tool ends, and dies with it (PR_SET_PDEATHSIG). Unless `args`
// name a state folder (--state-dir or --no-state), it gets a fresh one of its
// own, removed when it ends: a run starts from the level file, not from a
// session an earlier run left, and pays for its journal as a real one does.
class server_process {
 public:
  server_process(const std::string& binary, const std::vector<std::string>& args,
                 const std::string& log_path);
  server_process(const server_process&) = delete;
  server_process& operator=(const server_process&) = delete;
  ~server_process();

  // Waits for the editor link; returns the endpoint to connect to.
  endpoint wait_ready(std::chrono::seconds limit);
  // SIGTERM, then SIGKILL after 5 s; waits for the process.
  void stop();
  bool running();

  pid_t pid() const { return pid_; }
  const std::string& binary() const { return binary_; }
  const std::string& log_path() const { return log_path_; }
  // How the process ended ("exit 0", "signal 11 (Segmentation fault)"), once it has;
  // `clean` is an exit with status 0.
  std::optional<std::string> ended() const;
  bool ended_cleanly() const;
  // Whether the process ended before stop() was called: a crash or an exit of its own.
  bool ended_by_itself() const { return ended_by_itself_; }
  std::string tail_of_log() const;

 private:
  void read_stdout(int fd, int log_fd);
  void on_line(const std::string& line);
  void reap(int status, bool by_itself);

  std::string binary_;
  std::string log_path_;
  pid_t pid_ = -1;
  int status_ = 0;
  bool reaped_ = false;
  bool ended_by_itself_ = false;
  std::thread reader_;
  std::mutex mutex_;
  std::condition_variable cv_;
  std::string port_;
  std::string editor_link_;
  std::string viewer_link_;
  bool eof_ = false;
  std::string state_dir_;  // made here; empty when the caller chose
};

}  // namespace roomcast::bench
