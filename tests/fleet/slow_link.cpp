#include "tests/fleet/slow_link.hpp"

#include <arpa/inet.h>
#include <netinet/in.h>
#include <netinet/tcp.h>
#include <sys/socket.h>
#include <unistd.h>

#include <deque>
#include <stdexcept>
#include <string>

namespace roomcast::test {
namespace {

using clock = std::chrono::steady_clock;

sockaddr_in loopback(std::uint16_t port) {
  sockaddr_in a{};
  a.sin_family = AF_INET;
  a.sin_port = htons(port);
  a.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
  return a;
}

bool write_all(int fd, const char* data, std::size_t size) {
  while (size > 0) {
    const ssize_t n = ::send(fd, data, size, MSG_NOSIGNAL);
    if (n <= 0) return false;
    data += n;
    size -= std::size_t(n);
  }
  return true;
}

}  // namespace

slow_link::slow_link(std::uint16_t to_port, std::chrono::milliseconds delay)
    : to_port_(to_port), delay_(delay) {
  listener_ = ::socket(AF_INET, SOCK_STREAM, 0);
  sockaddr_in any = loopback(0);
  socklen_t size = sizeof any;
  if (listener_ < 0 || ::bind(listener_, reinterpret_cast<sockaddr*>(&any), sizeof any) != 0 ||
      ::listen(listener_, 64) != 0 || ::getsockname(listener_, reinterpret_cast<sockaddr*>(&any), &size) != 0)
    throw std::runtime_error("slow_link: cannot listen on loopback");
  port_ = ntohs(any.sin_port);
  acceptor_ = std::thread([this] { accept_loop(); });
}

slow_link::~slow_link() {
  stopping_ = true;
  // A connection of its own wakes the accept.
  const int wake = ::socket(AF_INET, SOCK_STREAM, 0);
  const sockaddr_in self = loopback(port_);
  (void)::connect(wake, reinterpret_cast<const sockaddr*>(&self), sizeof self);
  acceptor_.join();
  ::close(wake);
  {
    std::lock_guard lock(mutex_);
    for (int fd : sockets_) ::shutdown(fd, SHUT_RDWR);
  }
  for (auto& t : threads_) t.join();
  for (int fd : sockets_) ::close(fd);
  ::close(listener_);
}

void slow_link::accept_loop() {
  for (;;) {
    const int client = ::accept(listener_, nullptr, nullptr);
    if (stopping_) {
      if (client >= 0) ::close(client);
      return;
    }
    if (client < 0) continue;
    const int upstream = ::socket(AF_INET, SOCK_STREAM, 0);
    const sockaddr_in to = loopback(to_port_);
    if (::connect(upstream, reinterpret_cast<const sockaddr*>(&to), sizeof to) != 0) {
      ::close(client);
      ::close(upstream);
      continue;
    }
    const int one = 1;
    ::setsockopt(client, IPPROTO_TCP, TCP_NODELAY, &one, sizeof one);
    ::setsockopt(upstream, IPPROTO_TCP, TCP_NODELAY, &one, sizeof one);
    std::lock_guard lock(mutex_);
    sockets_.push_back(client);
    sockets_.push_back(upstream);
    threads_.emplace_back([this, client, upstream] { pump(client, upstream); });
    threads_.emplace_back([this, client, upstream] { pump(upstream, client); });
  }
}

// Reads `from` and writes each piece to `to` `delay_` after it came; a
// writer thread of its own keeps the pieces' order and their delays.
void slow_link::pump(int from, int to) {
  struct piece {
    clock::time_point due;
    std::string data;
  };
  std::mutex m;
  std::condition_variable ready;
  std::deque<piece> queue;
  bool ended = false;
  std::thread writer([&] {
    std::unique_lock lock(m);
    for (;;) {
      ready.wait(lock, [&] { return ended || !queue.empty(); });
      if (queue.empty()) return;
      piece next = std::move(queue.front());
      queue.pop_front();
      lock.unlock();
      std::this_thread::sleep_until(next.due);
      const bool sent = write_all(to, next.data.data(), next.data.size());
      lock.lock();
      if (!sent) return;
    }
  });
  char buffer[16384];
  for (;;) {
    const ssize_t n = ::recv(from, buffer, sizeof buffer, 0);
    if (n <= 0) break;
    std::lock_guard lock(m);
    queue.push_back({clock::now() + delay_, std::string(buffer, std::size_t(n))});
    ready.notify_one();
  }
  {
    std::lock_guard lock(m);
    ended = true;
    ready.notify_one();
  }
  writer.join();
  ::shutdown(to, SHUT_WR);
}

}  // namespace roomcast::test
