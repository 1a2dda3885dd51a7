#include "bench_support.hpp"

#include <fcntl.h>
#include <signal.h>
#include <sys/prctl.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <cctype>
#include <cerrno>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <deque>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <sstream>

#include <boost/asio.hpp>

#ifndef ROOMCAST_SOURCE_DIR
#define ROOMCAST_SOURCE_DIR "."
#endif

namespace roomcast::bench {

namespace net = boost::asio;
namespace json = boost::json;
namespace fs = std::filesystem;
using tcp = net::ip::tcp;
using namespace std::chrono_literals;

std::vector<std::string> split(const std::string& text, char sep) {
  std::vector<std::string> parts;
  std::string part;
  std::istringstream in(text);
  while (std::getline(in, part, sep))
    if (!part.empty()) parts.push_back(part);
  return parts;
}

int parse_int(const std::string& s, int lo, int hi, const std::string& what) {
  char* end = nullptr;
  const long v = std::strtol(s.c_str(), &end, 10);
  if (s.empty() || *end != '\0' || v < lo || v > hi)
    throw failure{what + ": expected an integer in " + std::to_string(lo) + ".." + std::to_string(hi) +
                  ", got \"" + s + "\""};
  return int(v);
}

std::pair<int, int> parse_size(const std::string& text) {
  const auto x = text.find_first_of("xX");
  if (x == std::string::npos) throw failure{"--size: expected WxH, got \"" + text + "\""};
  return {parse_int(text.substr(0, x), 16, 3840, "--size width"),
          parse_int(text.substr(x + 1), 16, 2160, "--size height")};
}

std::string fmt(const char* f, double v) {
  char buf[64];
  std::snprintf(buf, sizeof buf, f, v);
  return buf;
}

// ---------------------------------------------------------------------------------
// Where the server is.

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
  for (const auto& kv : split(link.substr(q + 1), '&')) {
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

unsigned short free_loopback_port() {
  net::io_context ioc;
  tcp::acceptor acceptor(ioc, tcp::endpoint(net::ip::make_address("127.0.0.1"), 0));
  return acceptor.local_endpoint().port();
}

server_process::server_process(const std::string& binary, const std::vector<std::string>& args,
                               const std::string& log_path)
    : log_path_(log_path) {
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

// ---------------------------------------------------------------------------------
// Frames.

std::uint32_t le32(const unsigned char* p) {
  return std::uint32_t(p[0]) | std::uint32_t(p[1]) << 8 | std::uint32_t(p[2]) << 16 |
         std::uint32_t(p[3]) << 24;
}

std::uint16_t le16(const unsigned char* p) {
  return std::uint16_t(p[0] | p[1] << 8);
}

std::optional<frame_header> parse_frame_header(const unsigned char* p, std::size_t size) {
  if (size < frame_header_size || std::memcmp(p, "RCF1", 4) != 0) return std::nullopt;
  return frame_header{le32(p + 4), le32(p + 8),           le16(p + 12), le16(p + 14),
                      p[16],       {p[17], p[18], p[19]}, le32(p + 20), le32(p + 24)};
}

void frame_checker::check(const frame_header& h, const unsigned char* image, std::size_t size,
                          std::uint32_t last_sent_seq, int width, int height, const std::string& format,
                          const std::function<void(std::string)>& note) {
  if (h.number <= last_number_)
    note("frame number " + std::to_string(h.number) + " after " + std::to_string(last_number_));
  if (checked_ == 0 && h.number != 1) note("first frame is number " + std::to_string(h.number));
  if (h.seq < last_seq_)
    note("input seq went back from " + std::to_string(last_seq_) + " to " + std::to_string(h.seq));
  if (h.seq > last_sent_seq)
    note("frame says input seq " + std::to_string(h.seq) + " was applied, last sent " +
         std::to_string(last_sent_seq));
  if (h.width != width || h.height != height)
    note("frame is " + std::to_string(h.width) + "x" + std::to_string(h.height) + ", view is " +
         std::to_string(width) + "x" + std::to_string(height));
  const int want_format = format == "png" ? 2 : 1;
  if (h.format != want_format)
    note("frame format " + std::to_string(h.format) + ", asked " + std::to_string(want_format));
  if (h.reserved[0] || h.reserved[1] || h.reserved[2]) note("reserved header bytes 17..19 are not zero");
  if (want_format == 1 && (size < 4 || image[0] != 0xFF || image[1] != 0xD8 || image[size - 2] != 0xFF ||
                           image[size - 1] != 0xD9))
    note("frame " + std::to_string(h.number) + " is not a complete JPEG (SOI..EOI)");
  if (want_format == 2 && (size < 8 || std::memcmp(image, "\x89PNG\r\n\x1a\n", 8) != 0))
    note("frame " + std::to_string(h.number) + " is not a PNG");
  last_number_ = h.number;
  last_seq_ = std::max(last_seq_, h.seq);
  ++checked_;
}

// ---------------------------------------------------------------------------------
// JSON helpers.

std::optional<double> json_number(const json::value* v) {
  if (!v) return std::nullopt;
  if (v->is_double()) return v->get_double();
  if (v->is_int64()) return double(v->get_int64());
  if (v->is_uint64()) return double(v->get_uint64());
  return std::nullopt;
}

std::optional<std::array<double, 3>> json_vec3(const json::value* v) {
  if (!v || !v->is_array() || v->as_array().size() != 3) return std::nullopt;
  std::array<double, 3> out{};
  for (std::size_t i = 0; i < 3; ++i) {
    const auto n = json_number(&v->as_array()[i]);
    if (!n) return std::nullopt;
    out[i] = *n;
  }
  return out;
}

std::string json_string(const json::object& o, std::string_view key) {
  const json::value* v = o.if_contains(key);
  return v && v->is_string() ? std::string(v->as_string()) : std::string();
}

// ---------------------------------------------------------------------------------
// What /proc says.

double machine_busy_seconds() {
  std::ifstream in("/proc/stat");
  std::string cpu;
  unsigned long long v[8] = {};
  in >> cpu;
  for (auto& x : v) in >> x;
  if (cpu != "cpu") return -1;
  // user nice system idle iowait irq softirq steal: busy is all but idle and iowait.
  return double(v[0] + v[1] + v[2] + v[5] + v[6] + v[7]) / double(::sysconf(_SC_CLK_TCK));
}

double process_cpu_seconds(pid_t pid) {
  std::ifstream in("/proc/" + std::to_string(pid) + "/stat");
  std::string stat((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  // Fields after the command name, which is in parentheses and may hold spaces.
  const auto close = stat.rfind(')');
  if (close == std::string::npos) return -1;
  std::istringstream fields(stat.substr(close + 2));
  std::string f;
  unsigned long long utime = 0, stime = 0;
  for (int i = 3; i <= 15 && fields >> f; ++i) {
    if (i == 14) utime = std::stoull(f);
    if (i == 15) stime = std::stoull(f);
  }
  return double(utime + stime) / double(::sysconf(_SC_CLK_TCK));
}

long long process_status_kib(pid_t pid, const std::string& field) {
  std::ifstream in("/proc/" + std::to_string(pid) + "/status");
  const std::string key = field + ":";
  for (std::string line; std::getline(in, line);) {
    if (line.rfind(key, 0) != 0) continue;
    std::istringstream value(line.substr(key.size()));
    long long kib = -1;
    value >> kib;
    return kib;
  }
  return -1;
}

double percentile(const std::vector<double>& sorted, double p) {
  if (sorted.empty()) return 0;
  std::size_t rank = std::size_t(std::ceil(p * double(sorted.size())));
  rank = std::clamp<std::size_t>(rank, 1, sorted.size());
  return sorted[rank - 1];
}

}  // namespace roomcast::bench
