#pragma once

#include <sys/types.h>

#include <cstdint>
#include <filesystem>

#include "server/fleet/redis.hpp"

namespace roomcast::test {

// redis-server as a child process on a free loopback port, its data in
// `dir` (append-only file, fsync on every write, as fleet mode asks), for
// tests that kill it, stop it and start it again on the same port.
class redis_process {
 public:
  explicit redis_process(std::filesystem::path dir);
  ~redis_process();  // SIGKILL if running
  redis_process(const redis_process&) = delete;
  redis_process& operator=(const redis_process&) = delete;

  std::uint16_t port() const { return port_; }
  fleet::redis_address address() const { return {"127.0.0.1", port_}; }
  std::string url() const { return address().url(); }
  // Starts it (again) and waits until it answers PING; throws when it does not.
  void start();
  // SIGKILL, then waits for the process to be gone.
  void kill();
  void signal(int sig) const;

 private:
  std::filesystem::path dir_;
  std::uint16_t port_ = 0;
  pid_t pid_ = -1;
};

// Whether redis-server is installed (the fleet tests are skipped without it).
bool have_redis_server();

}  // namespace roomcast::test
