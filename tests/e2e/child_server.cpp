#include "tests/e2e/child_server.hpp"

#include <fcntl.h>
#include <poll.h>
#include <signal.h>
#include <sys/resource.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <fstream>
#include <regex>
#include <sstream>
#include <stdexcept>
#include <thread>

#include "tests/e2e/server_test_support.hpp"

namespace roomcast::test {

namespace {

// The token in a link ".../?session=lobby#token=<hex>".
std::string token_of(const std::string& out, const std::string& label) {
  std::smatch m;
  if (!std::regex_search(out, m, std::regex(label + " link: \\S*token=([0-9A-Za-z_-]+)"))) return {};
  return m[1];
}

}  // namespace

child_server::child_server(options o) {
  log_file_ = o.state.parent_path() /
              ("server-" + std::to_string(::getpid()) + "-" +
               std::to_string(std::chrono::steady_clock::now().time_since_epoch().count()) + ".log");
  std::vector<std::string> args{ROOMCAST_SERVER_BIN, "--port",    "0",       "--levels",
                                o.levels.string(),   "--level",   "default", "--state-dir",
                                o.state.string(),    "--threads", "2"};
  args.insert(args.end(), o.extra_args.begin(), o.extra_args.end());
  std::vector<char*> argv;
  for (auto& a : args) argv.push_back(a.data());
  argv.push_back(nullptr);

  int out[2];
  if (::pipe2(out, O_CLOEXEC) != 0) throw std::runtime_error("pipe failed");
  pid_ = ::fork();
  if (pid_ < 0) throw std::runtime_error("fork failed");
  if (pid_ == 0) {
    // The child: only async-signal-safe calls until exec.
    ::dup2(out[1], 1);
    const int err = ::open(log_file_.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
    if (err >= 0) ::dup2(err, 2);
    if (o.file_size_limit) {
      rlimit r{*o.file_size_limit, *o.file_size_limit};
      ::setrlimit(RLIMIT_FSIZE, &r);
    }
    ::execv(argv[0], argv.data());
    ::_exit(127);
  }
  ::close(out[1]);
  std::string text;
  const auto deadline = std::chrono::steady_clock::now() + long_wait;
  while (std::chrono::steady_clock::now() < deadline) {
    pollfd p{out[0], POLLIN, 0};
    if (::poll(&p, 1, 100) <= 0) continue;
    char buf[4096];
    const ssize_t n = ::read(out[0], buf, sizeof buf);
    if (n <= 0) break;
    text.append(buf, std::size_t(n));
    std::smatch m;
    if (text.find("admin token:") != std::string::npos &&
        std::regex_search(text, m, std::regex("listening on https?://[0-9.]+:([0-9]+)"))) {
      port_ = std::uint16_t(std::stoi(m[1]));
      editor_token_ = token_of(text, "editor");
      viewer_token_ = token_of(text, "viewer");
      break;
    }
  }
  ::close(out[0]);  // the server writes nothing more to stdout
  if (port_ == 0 || editor_token_.empty()) {
    kill();
    throw std::runtime_error("the server did not start; stdout:\n" + text + "\nlog:\n" + log());
  }
}

child_server::~child_server() {
  kill();
}

void child_server::signal(int sig) const {
  if (pid_ > 0) ::kill(pid_, sig);
}

void child_server::kill() {
  if (pid_ <= 0) return;
  ::kill(pid_, SIGKILL);
  int status = 0;
  ::waitpid(pid_, &status, 0);
  pid_ = -1;
}

int child_server::stop() {
  if (pid_ <= 0) return -1;
  ::kill(pid_, SIGTERM);
  const auto deadline = std::chrono::steady_clock::now() + long_wait;
  int status = 0;
  while (std::chrono::steady_clock::now() < deadline) {
    const pid_t r = ::waitpid(pid_, &status, WNOHANG);
    if (r == pid_) {
      pid_ = -1;
      return WIFEXITED(status) ? WEXITSTATUS(status) : 128 + WTERMSIG(status);
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
  }
  kill();
  return -1;
}

std::string child_server::log() const {
  std::ifstream in(log_file_);
  std::stringstream s;
  s << in.rdbuf();
  return s.str();
}

}  // namespace roomcast::test
