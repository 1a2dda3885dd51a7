#include "tests/e2e/nginx_process.hpp"

#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cstdlib>
#include <fstream>
#include <thread>

#include <boost/asio/ip/tcp.hpp>

#include "tests/e2e/server_test_support.hpp"

namespace roomcast::test {

namespace asio = boost::asio;

std::uint16_t free_port() {
  asio::io_context ioc;
  asio::ip::tcp::acceptor a(ioc, {asio::ip::make_address("127.0.0.1"), 0});
  return a.local_endpoint().port();
}

bool have_nginx() {
  return std::system("command -v nginx >/dev/null 2>&1") == 0;
}

nginx_process::nginx_process(const std::filesystem::path& dir, const std::string& conf) {
  std::ofstream(dir / "nginx.conf") << conf;
  pid_ = ::fork();
  if (pid_ == 0) {
    const std::string prefix = dir.string() + "/", file = (dir / "nginx.conf").string();
    ::execlp("nginx", "nginx", "-p", prefix.c_str(), "-c", file.c_str(), "-e", "stderr", nullptr);
    ::_exit(127);
  }
}

nginx_process::~nginx_process() {
  if (pid_ <= 0) return;
  ::kill(pid_, SIGTERM);
  int status = 0;
  ::waitpid(pid_, &status, 0);
}

bool nginx_process::wait_listening(std::uint16_t port) {
  const auto deadline = std::chrono::steady_clock::now() + long_wait;
  while (std::chrono::steady_clock::now() < deadline) {
    asio::io_context ioc;
    asio::ip::tcp::socket s(ioc);
    boost::system::error_code ec;
    s.connect({asio::ip::make_address("127.0.0.1"), port}, ec);
    if (!ec) return true;
    int status = 0;
    if (::waitpid(pid_, &status, WNOHANG) == pid_) {  // nginx gave up
      pid_ = -1;
      return false;
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
  }
  return false;
}

}  // namespace roomcast::test
