#pragma once

#include <sys/types.h>

#include <cstdint>
#include <filesystem>
#include <optional>
#include <string>
#include <vector>

namespace roomcast::test {

// The real server binary as a child process, for what an in-process server
// cannot show: being killed with SIGKILL, or running under a file size limit.
// Its stdout is read until it has printed its links; stderr goes to a file.
class child_server {
 public:
  struct options {
    std::filesystem::path levels, state;
    std::vector<std::string> extra_args;
    std::optional<std::uint64_t> file_size_limit;  // RLIMIT_FSIZE in bytes
  };
  // Starts the binary and waits (up to long_wait) for its links; throws when
  // it does not start.
  explicit child_server(options o);
  ~child_server();  // SIGKILL if still running
  child_server(const child_server&) = delete;
  child_server& operator=(const child_server&) = delete;

  std::uint16_t port() const { return port_; }
  const std::string& editor_token() const { return editor_token_; }
  const std::string& viewer_token() const { return viewer_token_; }
  // Sends a signal (SIGHUP: read the TLS files again).
  void signal(int sig) const;
  // SIGKILL, then waits for the process to be gone.
  void kill();
  // SIGTERM; the exit status once it has exited (-1 when it did not in time).
  int stop();
  // What the server logged so far.
  std::string log() const;

 private:
  pid_t pid_ = -1;
  std::uint16_t port_ = 0;
  std::string editor_token_, viewer_token_;
  std::filesystem::path log_file_;
};

}  // namespace roomcast::test
