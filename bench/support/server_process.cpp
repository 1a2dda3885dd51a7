#include "bench/support/server_process.hpp"

#include <fcntl.h>
#include <signal.h>
#include <sys/prctl.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <cctype>
#include <cerrno>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <deque>
#include <filesystem>
#include <fstream>

#include "bench/support/bench_support.hpp"

#ifndef ROOMCAST_SOURCE_DIR
#define ROOMCAST_SOURCE_DIR "."
#endif

namespace roomcast::bench {

namespace fs = std::filesystem;
using namespace std::chrono_literals;

endpoint parse_ws_url(const std::string& url) {
  const std::string scheme = "ws://";
  if (url.rfind(scheme, 0) != 0) throw failure{"--url: expected ws://HOST:PORT/ws, got \"" + url + "\""};
  std::string rest = url.substr(scheme.size());
  endpoint e;
  const auto slash = rest.find('/');
  if (slash != std::string::npos) {
    e.path = rest.substr(slash);
    rest = rest.substr(0, slash);
    if (e.path == "/") e.path = "/ws";
  }
  const auto colon = rest.rfind(':');
  if (colon == std::string::npos || colon + 1 == rest.size())
    throw failure{"--url: the port is missing in \"" + url + "\""};
  e.host = rest.substr(0, colon);
  e.port = rest.substr(colon + 1);
  parse_int(e.port, 1, 65535, "--url port");
  return e;
}

std::string percent_decode(const std::string& s) {
  std::string out;
  for (std::size_t i = 0; i < s.size(); ++i) {
    if (s[i] == '%' && i + 2 < s.size() && std::isxdigit(static_cast<unsigned char>(s[i + 1])) &&
        std::isxdigit(static_cast<unsigned char>(s[i + 2]))) {
      out += char(std::stoi(s.substr(i + 1, 2), nullptr, 16));
      i += 2;
    } else if (s[i] == '+') {
      out += ' ';
    } else {
      out += s[i];
    }
  }
  return out;
}

std::string query_param(const std::string& link, const std::string& name) {
  const auto q = link.find('?');
  if (q == std::string::npos) return {};
  // The token is in the fragment ("?session=lobby#token=..."): read both.
  std::string params = link.substr(q + 1);
  std::replace(params.begin(), params.end(), '#', '&');
  for (const auto& kv : split(params, '&')) {
    const auto eq = kv.find('=');
    if (kv.substr(0, eq) == name) return eq == std::string::npos ? "" : percent_decode(kv.substr(eq + 1));
  }
  return {};
}

// Same build tree first (a tool built beside the server measures that build),
// then the release tree scripts/test makes, then build/server.
std::string find_server_binary(const std::string& hint) {
  std::vector<fs::path> candidates;
  std::error_code ec;
  const fs::path self = fs::read_symlink("/proc/self/exe", ec);
  if (!ec) candidates.push_back(self.parent_path().parent_path() / "server" / "roomcast");
  candidates.push_back(fs::path(ROOMCAST_SOURCE_DIR) / "build/release/server/roomcast");
  candidates.push_back(fs::path(ROOMCAST_SOURCE_DIR) / "build/server/server/roomcast");
  for (const auto& c : candidates)
    if (::access(c.c_str(), X_OK) == 0) return fs::weakly_canonical(c).string();
  std::string tried;
  for (const auto& c : candidates) tried += "\n  " + c.string();
  throw failure{"no roomcast binary found; " + hint + ". Tried:" + tried};
}

server_process::server_process(const std::string& binary, const std::vector<std::string>& args,
                               const std::string& log_path)
    : binary_(binary), log_path_(log_path) {
  const int log_fd = ::open(log_path.c_str(), O_WRONLY | O_CREAT | O_TRUNC | O_CLOEXEC, 0644);
  if (log_fd < 0) throw failure{"cannot write the server log " + log_path + ": " + std::strerror(errno)};
  int out[2];
  if (::pipe2(out, O_CLOEXEC) != 0) throw failure{std::string("pipe: ") + std::strerror(errno)};
  std::vector<std::string> argv_strings{binary};
  argv_strings.insert(argv_strings.end(), args.begin(), args.end());
  if (std::find_if(args.begin(), args.end(), [](const std::string& a) {
        return a == "--no-state" || a.starts_with("--state-dir");
      }) == args.end()) {
    std::string tmpl = (std::filesystem::temp_directory_path() / "roomcast-bench-state-XXXXXX").string();
    if (!::mkdtemp(tmpl.data())) throw failure{std::string("mkdtemp: ") + std::strerror(errno)};
    state_dir_ = tmpl;
    argv_strings.insert(argv_strings.end(), {"--state-dir", state_dir_});
  }
  std::vector<char*> argv;
  for (auto& a : argv_strings) argv.push_back(a.data());
  argv.push_back(nullptr);
  pid_ = ::fork();
  if (pid_ < 0) throw failure{std::string("fork: ") + std::strerror(errno)};
  if (pid_ == 0) {
    ::prctl(PR_SET_PDEATHSIG, SIGTERM);
    ::dup2(out[1], STDOUT_FILENO);
    ::dup2(log_fd, STDERR_FILENO);
    ::execv(binary.c_str(), argv.data());
    std::fprintf(stderr, "exec %s: %s\n", binary.c_str(), std::strerror(errno));
    ::_exit(127);
  }
  ::close(out[1]);
  reader_ = std::thread([this, fd = out[0], log_fd] { read_stdout(fd, log_fd); });
}

server_process::~server_process() {
  stop();
  if (reader_.joinable()) reader_.join();
  if (!state_dir_.empty()) {
    std::error_code ignored;
    std::filesystem::remove_all(state_dir_, ignored);
  }
}

endpoint server_process::wait_ready(std::chrono::seconds limit) {
  std::unique_lock lock(mutex_);
  cv_.wait_for(lock, limit, [&] { return !editor_link_.empty() || eof_; });
  if (editor_link_.empty()) {
    lock.unlock();
    stop();
    throw failure{"the server did not print its editor link within " + std::to_string(limit.count()) +
                  " s; its output:\n" + tail_of_log()};
  }
  // The viewer link is the next line; a server that prints none has no viewers.
  cv_.wait_for(lock, 2s, [&] { return !viewer_link_.empty() || eof_; });
  endpoint e;
  e.port = port_;
  e.session = query_param(editor_link_, "session");
  e.token = query_param(editor_link_, "token");
  e.viewer_token = query_param(viewer_link_, "token");
  if (e.session.empty()) e.session = "lobby";
  return e;
}

void server_process::reap(int status, bool by_itself) {
  status_ = status;
  reaped_ = true;
  ended_by_itself_ = by_itself;
  pid_ = 0;
}

void server_process::stop() {
  if (pid_ <= 0) return;
  int status = 0;
  if (::waitpid(pid_, &status, WNOHANG) == pid_) return reap(status, true);
  ::kill(pid_, SIGTERM);
  for (int i = 0; i < 50; ++i) {
    if (::waitpid(pid_, &status, WNOHANG) == pid_) return reap(status, false);
    std::this_thread::sleep_for(100ms);
  }
  ::kill(pid_, SIGKILL);
  ::waitpid(pid_, &status, 0);
  reap(status, false);
}

bool server_process::running() {
  if (pid_ <= 0) return false;
  int status = 0;
  if (::waitpid(pid_, &status, WNOHANG) == pid_) reap(status, true);
  return pid_ > 0;
}

std::optional<std::string> server_process::ended() const {
  if (!reaped_) return std::nullopt;
  if (WIFEXITED(status_)) return "exit " + std::to_string(WEXITSTATUS(status_));
  if (WIFSIGNALED(status_))
    return "signal " + std::to_string(WTERMSIG(status_)) + " (" + ::strsignal(WTERMSIG(status_)) + ")";
  return "status " + std::to_string(status_);
}

bool server_process::ended_cleanly() const {
  return reaped_ && WIFEXITED(status_) && WEXITSTATUS(status_) == 0;
}

std::string server_process::tail_of_log() const {
  std::ifstream in(log_path_);
  std::deque<std::string> lines;
  for (std::string line; std::getline(in, line);) {
    lines.push_back(line);
    if (lines.size() > 20) lines.pop_front();
  }
  std::string out;
  for (const auto& l : lines) out += "  | " + l + "\n";
  return out;
}

void server_process::read_stdout(int fd, int log_fd) {
  std::string pending;
  char buf[4096];
  for (;;) {
    const ssize_t n = ::read(fd, buf, sizeof buf);
    if (n < 0 && errno == EINTR) continue;
    if (n <= 0) break;
    // The log is best effort: a failed write must not stop the reading.
    [[maybe_unused]] const ssize_t written = ::write(log_fd, buf, std::size_t(n));
    pending.append(buf, std::size_t(n));
    for (auto nl = pending.find('\n'); nl != std::string::npos; nl = pending.find('\n')) {
      on_line(pending.substr(0, nl));
      pending.erase(0, nl + 1);
    }
  }
  ::close(fd);
  ::close(log_fd);
  std::lock_guard lock(mutex_);
  eof_ = true;
  cv_.notify_all();
}

void server_process::on_line(const std::string& line) {
  std::lock_guard lock(mutex_);
  const std::string listening = "roomcast listening on ";
  const std::string editor = "editor link: ";
  const std::string viewer = "viewer link: ";
  if (auto at = line.find(listening); at != std::string::npos) {
    const std::string url = line.substr(at + listening.size());
    const auto colon = url.rfind(':');
    if (colon != std::string::npos) {
      std::string port;
      for (char c : url.substr(colon + 1))
        if (std::isdigit(static_cast<unsigned char>(c)))
          port += c;
        else
          break;
      port_ = port;
    }
  } else if (auto at2 = line.find(editor); at2 != std::string::npos) {
    editor_link_ = line.substr(at2 + editor.size());
    while (!editor_link_.empty() && std::isspace(static_cast<unsigned char>(editor_link_.back())))
      editor_link_.pop_back();
    // Without a "listening" line first, take the port from the link itself.
    if (port_.empty()) {
      const auto scheme = editor_link_.find("://");
      const auto path = editor_link_.find('/', scheme == std::string::npos ? 0 : scheme + 3);
      const auto colon = editor_link_.rfind(':', path);
      if (colon != std::string::npos && colon > scheme)
        port_ = editor_link_.substr(colon + 1, path - colon - 1);
    }
  } else if (auto at3 = line.find(viewer); at3 != std::string::npos) {
    viewer_link_ = line.substr(at3 + viewer.size());
    while (!viewer_link_.empty() && std::isspace(static_cast<unsigned char>(viewer_link_.back())))
      viewer_link_.pop_back();
  }
  cv_.notify_all();
}

}  // namespace roomcast::bench
