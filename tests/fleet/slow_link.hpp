#pragma once

#include <atomic>
#include <chrono>
#include <condition_variable>
#include <cstdint>
#include <memory>
#include <mutex>
#include <thread>
#include <vector>

namespace roomcast::test {

// A TCP proxy on a free loopback port to `to_port` that holds everything it
// forwards, both ways, for `delay` before passing it on, in order: a slow
// network link in front of a real redis-server. Plain POSIX sockets and a
// thread per direction of each connection, so that nothing of it runs on
// the threads of the server it serves.
class slow_link {
 public:
  slow_link(std::uint16_t to_port, std::chrono::milliseconds delay);
  ~slow_link();  // closes every connection
  slow_link(const slow_link&) = delete;
  slow_link& operator=(const slow_link&) = delete;

  std::uint16_t port() const { return port_; }
  std::string url() const { return "redis://127.0.0.1:" + std::to_string(port_); }

 private:
  void accept_loop();
  void pump(int from, int to);

  std::uint16_t to_port_;
  std::chrono::milliseconds delay_;
  int listener_ = -1;
  std::uint16_t port_ = 0;
  std::atomic<bool> stopping_{false};
  std::mutex mutex_;
  std::vector<int> sockets_;  // every connection's two ends, to shut down at the end
  std::vector<std::thread> threads_;
  std::thread acceptor_;
};

}  // namespace roomcast::test
