// roomcast-latency: input-to-frame latency and frame rate of a roomcast server as N
// WebSocket clients on this machine see them. A benchmark, not a test: it reports
// numbers, checks the frames it gets against protocol v1, and fails only when it
// cannot measure at all.
//
// Each client joins the session as an editor, asks for a view, then repeatedly sends
// one input message with a new "seq" and waits for the first frame whose header
// says that input was applied (bytes 8..11 >= seq). The time between the two is one
// latency sample. Every frame is acked at once, as a browser that draws instantly
// would. All clients run on one thread so the benchmark takes as little CPU from the
// server as it can: it never decodes a JPEG.

#include <fcntl.h>
#include <signal.h>
#include <sys/prctl.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <cctype>
#include <chrono>
#include <cmath>
#include <condition_variable>
#include <cstdint>
#include <cstdio>
#include <cstring>
#include <deque>
#include <filesystem>
#include <fstream>
#include <functional>
#include <iostream>
#include <memory>
#include <mutex>
#include <optional>
#include <random>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include <CLI/CLI.hpp>
#include <boost/asio.hpp>
#include <boost/beast/core.hpp>
#include <boost/beast/websocket.hpp>
#include <boost/json.hpp>

#ifndef ROOMCAST_SOURCE_DIR
#define ROOMCAST_SOURCE_DIR "."
#endif

namespace roomcast::bench {
namespace {

namespace beast = boost::beast;
namespace websocket = beast::websocket;
namespace net = boost::asio;
namespace json = boost::json;
namespace fs = std::filesystem;
using tcp = net::ip::tcp;
using clock_type = std::chrono::steady_clock;
using namespace std::chrono_literals;

struct failure {
  std::string message;
};

// ---------------------------------------------------------------------------------
// Options and the runs they ask for.

enum class input_kind { key, keys, look };

struct options {
  std::string clients = "1,2,4,8";
  std::string sizes = "1280x720";
  bool plan_given = false;
  double seconds = 10;
  double warmup = 1;
  std::string input = "key";
  int gap_ms = 50;
  int timeout_ms = 2000;
  std::string format = "jpeg";
  int quality = 75;
  int max_fps = 60;
  std::string server;
  std::string levels = ROOMCAST_SOURCE_DIR "/levels";
  std::string level = "default";
  std::string web = ROOMCAST_SOURCE_DIR "/web";
  std::optional<int> server_threads;
  std::string server_log;
  std::string url;
  std::string token;
  std::string session = "lobby";
  std::string csv;
};

struct run_plan {
  int clients;
  int width;
  int height;
};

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

std::vector<run_plan> make_plan(const options& o) {
  std::vector<run_plan> plan;
  for (const auto& size : split(o.sizes, ',')) {
    const auto [w, h] = parse_size(size);
    for (const auto& n : split(o.clients, ',')) plan.push_back({parse_int(n, 1, 256, "--clients"), w, h});
  }
  // The issue's second target is about four small views; measure it unless the
  // user chose the runs.
  if (!o.plan_given) plan.push_back({4, 640, 360});
  if (plan.empty()) throw failure{"no runs: --clients and --size must name at least one each"};
  return plan;
}

input_kind parse_input(const std::string& s) {
  if (s == "key") return input_kind::key;
  if (s == "keys") return input_kind::keys;
  if (s == "look") return input_kind::look;
  throw failure{"--input: expected key, keys or look, got \"" + s + "\""};
}

// ---------------------------------------------------------------------------------
// Where the server is.

struct endpoint {
  std::string host = "127.0.0.1";
  std::string port;
  std::string path = "/ws";
  std::string session = "lobby";
  std::string token;
};

// Accepts ws://HOST:PORT[/PATH]; a path of "/" or none means /ws.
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

// Same build tree first (a benchmark built beside the server measures that build),
// then the release tree scripts/test makes, then build/server.
std::string find_server_binary() {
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
  throw failure{"no roomcast binary found; build it or pass --server PATH (or --url). Tried:" + tried};
}

unsigned short free_loopback_port() {
  net::io_context ioc;
  tcp::acceptor acceptor(ioc, tcp::endpoint(net::ip::make_address("127.0.0.1"), 0));
  return acceptor.local_endpoint().port();
}

// The server this benchmark started: a child process whose stdout is read for the
// links and then copied to the log, with stderr going straight to the log. It lives
// until the benchmark ends, and dies with it (PR_SET_PDEATHSIG).
class server_process {
 public:
  server_process(const std::string& binary, const std::vector<std::string>& args, const std::string& log_path)
      : log_path_(log_path) {
    const int log_fd = ::open(log_path.c_str(), O_WRONLY | O_CREAT | O_TRUNC | O_CLOEXEC, 0644);
    if (log_fd < 0) throw failure{"cannot write the server log " + log_path + ": " + std::strerror(errno)};
    int out[2];
    if (::pipe2(out, O_CLOEXEC) != 0) throw failure{std::string("pipe: ") + std::strerror(errno)};
    std::vector<std::string> argv_strings{binary};
    argv_strings.insert(argv_strings.end(), args.begin(), args.end());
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

  server_process(const server_process&) = delete;
  server_process& operator=(const server_process&) = delete;

  ~server_process() {
    stop();
    if (reader_.joinable()) reader_.join();
  }

  // Waits for the editor link; returns the endpoint to connect to.
  endpoint wait_ready(std::chrono::seconds limit) {
    std::unique_lock lock(mutex_);
    cv_.wait_for(lock, limit, [&] { return !editor_link_.empty() || eof_; });
    if (editor_link_.empty()) {
      lock.unlock();
      stop();
      throw failure{"the server did not print its editor link within " + std::to_string(limit.count()) +
                    " s; its output:\n" + tail_of_log()};
    }
    endpoint e;
    e.port = port_;
    e.session = query_param(editor_link_, "session");
    e.token = query_param(editor_link_, "token");
    if (e.session.empty()) e.session = "lobby";
    return e;
  }

  void stop() {
    if (pid_ <= 0) return;
    ::kill(pid_, SIGTERM);
    for (int i = 0; i < 50; ++i) {
      if (::waitpid(pid_, &status_, WNOHANG) == pid_) {
        pid_ = 0;
        return;
      }
      std::this_thread::sleep_for(100ms);
    }
    ::kill(pid_, SIGKILL);
    ::waitpid(pid_, &status_, 0);
    pid_ = 0;
  }

  bool running() {
    if (pid_ <= 0) return false;
    if (::waitpid(pid_, &status_, WNOHANG) == pid_) pid_ = 0;
    return pid_ > 0;
  }

  pid_t pid() const { return pid_; }
  const std::string& log_path() const { return log_path_; }

  std::string tail_of_log() const {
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

 private:
  void read_stdout(int fd, int log_fd) {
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

  void on_line(const std::string& line) {
    std::lock_guard lock(mutex_);
    const std::string listening = "roomcast listening on ";
    const std::string editor = "editor link: ";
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
    }
    cv_.notify_all();
  }

  std::string log_path_;
  pid_t pid_ = -1;
  int status_ = 0;
  std::thread reader_;
  std::mutex mutex_;
  std::condition_variable cv_;
  std::string port_;
  std::string editor_link_;
  bool eof_ = false;
};

// ---------------------------------------------------------------------------------
// One benchmark client.

struct run_config {
  endpoint where;
  int width = 1280;
  int height = 720;
  input_kind input = input_kind::key;
  std::string format = "jpeg";
  int quality = 75;
  int max_fps = 60;
  std::chrono::milliseconds gap{50};
  std::chrono::milliseconds input_timeout{2000};
};

// What every client of one run shares; touched only on the run's one thread.
struct run_phase {
  bool measuring = false;
  bool stopping = false;
  clock_type::time_point measure_start{};
};

struct client_stats {
  std::vector<double> latencies_ms;
  std::uint64_t frames = 0;  // received while measuring
  std::uint64_t bytes = 0;
  std::uint64_t render_us = 0;
  std::uint64_t encode_us = 0;
  std::uint64_t timeouts = 0;
  std::uint64_t server_errors = 0;
  std::vector<std::string> notes;  // protocol problems and server errors, first few
};

struct frame_header {
  std::uint32_t number;
  std::uint32_t seq;
  std::uint16_t width;
  std::uint16_t height;
  std::uint8_t format;
  std::uint8_t reserved[3];
  std::uint32_t render_us;
  std::uint32_t encode_us;
};

std::uint32_t le32(const unsigned char* p) {
  return std::uint32_t(p[0]) | std::uint32_t(p[1]) << 8 | std::uint32_t(p[2]) << 16 |
         std::uint32_t(p[3]) << 24;
}
std::uint16_t le16(const unsigned char* p) {
  return std::uint16_t(p[0] | p[1] << 8);
}

// One WebSocket connection to the server, from connect to close; owned by its run.
class bench_client {
 public:
  bench_client(net::io_context& ioc, const run_config& cfg, run_phase& phase, int index)
      : resolver_(ioc), ws_(ioc), input_timer_(ioc), cfg_(cfg), phase_(phase), rng_(unsigned(index) + 1) {}

  void start() {
    resolver_.async_resolve(
        cfg_.where.host, cfg_.where.port,
        [this](beast::error_code ec, tcp::resolver::results_type r) { on_resolve(ec, r); });
  }

  // Stops sending input and closes the connection politely once queued writes are out.
  void close() {
    closing_ = true;
    ++timer_generation_;
    input_timer_.cancel();
    if (!open_) return force_close();
    if (!writing_) do_close();
  }

  void force_close() {
    closing_ = true;
    input_timer_.cancel();
    resolver_.cancel();
    beast::get_lowest_layer(ws_).close();
  }

  bool ready() const { return joined_ && frames_seen_ > 0; }
  // True once the connection is gone and no operation of this client is left.
  bool finished() const { return finished_; }
  const std::string& failure_text() const { return failure_; }
  const client_stats& stats() const { return stats_; }
  std::uint64_t frames_seen() const { return frames_seen_; }

 private:
  void fail(beast::error_code ec, const char* what) {
    if (ec == net::error::operation_aborted || ec == websocket::error::closed) return;
    if (closing_) return;  // Whatever happens while closing is not the server's fault.
    if (failure_.empty()) failure_ = std::string(what) + ": " + ec.message();
  }

  // The read loop (or the connect before it) ended: nothing more will arrive.
  void on_dead() {
    finished_ = true;
    ++timer_generation_;
    input_timer_.cancel();
  }

  void note(std::string text) {
    if (stats_.notes.size() < 8) stats_.notes.push_back(std::move(text));
  }

  void on_resolve(beast::error_code ec, tcp::resolver::results_type results) {
    if (ec) {
      on_dead();
      return fail(ec, "resolve");
    }
    beast::get_lowest_layer(ws_).expires_after(5s);
    beast::get_lowest_layer(ws_).async_connect(
        results, [this](beast::error_code ec2, tcp::endpoint ep) { on_connect(ec2, ep); });
  }

  void on_connect(beast::error_code ec, tcp::endpoint ep) {
    if (ec) {
      on_dead();
      return fail(ec, "connect");
    }
    // Input messages are tiny; Nagle's algorithm would hold them back for an ack.
    beast::get_lowest_layer(ws_).socket().set_option(tcp::no_delay(true), ec);
    // The websocket stream has its own timeouts from here on.
    beast::get_lowest_layer(ws_).expires_never();
    ws_.set_option(websocket::stream_base::timeout::suggested(beast::role_type::client));
    ws_.set_option(websocket::stream_base::decorator(
        [](websocket::request_type& req) { req.set(beast::http::field::user_agent, "roomcast-latency"); }));
    ws_.read_message_max(64u << 20);
    ws_.text(true);
    host_header_ = cfg_.where.host + ":" + std::to_string(ep.port());
    ws_.async_handshake(host_header_, cfg_.where.path, [this](beast::error_code ec2) { on_handshake(ec2); });
  }

  void on_handshake(beast::error_code ec) {
    if (ec) {
      on_dead();
      return fail(ec, "handshake");
    }
    open_ = true;
    if (closing_) {
      do_read();  // Reads the close reply, then ends.
      return do_close();
    }
    json::object hello{
        {"type", "hello"},           {"protocol", 1},           {"session", cfg_.where.session},
        {"token", cfg_.where.token}, {"name", "latency-bench"}, {"width", cfg_.width},
        {"height", cfg_.height}};
    send(json::serialize(hello));
    do_read();
  }

  void do_read() {
    ws_.async_read(buffer_, [this](beast::error_code ec, std::size_t n) { on_read(ec, n); });
  }

  void on_read(beast::error_code ec, std::size_t) {
    if (ec) {
      on_dead();
      if (ec == websocket::error::closed && !closing_ && failure_.empty())
        failure_ =
            "the server closed the connection (code " + std::to_string(ws_.reason().code) +
            (ws_.reason().reason.empty()
                 ? ""
                 : ", \"" + std::string(ws_.reason().reason.data(), ws_.reason().reason.size()) + "\"") +
            ")";
      return fail(ec, "read");
    }
    const auto now = clock_type::now();
    if (ws_.got_binary())
      on_frame(static_cast<const unsigned char*>(buffer_.cdata().data()), buffer_.size(), now);
    else
      on_text(std::string_view(static_cast<const char*>(buffer_.cdata().data()), buffer_.size()));
    buffer_.consume(buffer_.size());
    do_read();
  }

  void on_text(std::string_view text) {
    beast::error_code ec;
    json::value v = json::parse(text, ec);
    if (ec || !v.is_object()) return note("server sent a text message that is not a JSON object");
    const auto& o = v.as_object();
    const json::string* type =
        o.contains("type") && o.at("type").is_string() ? &o.at("type").as_string() : nullptr;
    if (!type) return note("server message without a \"type\"");
    if (*type == "welcome") {
      if (joined_) return note("second welcome");
      joined_ = true;
      if (auto* role = o.if_contains("role"); !role || !role->is_string() || role->as_string() != "editor")
        note("welcome role is not \"editor\" (" + (role ? json::serialize(*role) : std::string("absent")) +
             ")");
      json::object view{{"type", "view"},        {"width", cfg_.width},     {"height", cfg_.height},
                        {"format", cfg_.format}, {"quality", cfg_.quality}, {"max_fps", cfg_.max_fps}};
      send(json::serialize(view));
    } else if (*type == "error") {
      ++stats_.server_errors;
      note("server error: " + std::string(text.substr(0, 200)));
    }
  }

  void on_frame(const unsigned char* p, std::size_t size, clock_type::time_point now) {
    if (!joined_) note("binary frame before welcome");
    if (size < 28 || std::memcmp(p, "RCF1", 4) != 0) {
      note("binary message of " + std::to_string(size) + " bytes without an RCF1 header");
      return;
    }
    frame_header h{le32(p + 4), le32(p + 8),           le16(p + 12), le16(p + 14),
                   p[16],       {p[17], p[18], p[19]}, le32(p + 20), le32(p + 24)};
    check_frame(h, p + 28, size - 28);
    ++frames_seen_;
    if (!closing_) send(R"({"type":"ack","frame":)" + std::to_string(h.number) + "}");

    if (phase_.measuring) {
      ++stats_.frames;
      stats_.bytes += size;
      stats_.render_us += h.render_us;
      stats_.encode_us += h.encode_us;
    }
    if (frames_seen_ == 1 && !closing_) return schedule_input();
    if (pending_ && h.seq >= seq_) {
      pending_ = false;
      if (phase_.measuring && sent_at_ >= phase_.measure_start)
        stats_.latencies_ms.push_back(std::chrono::duration<double, std::milli>(now - sent_at_).count());
      if (!closing_) schedule_input();
    }
  }

  void check_frame(const frame_header& h, const unsigned char* image, std::size_t size) {
    if (h.number <= last_number_)
      note("frame number " + std::to_string(h.number) + " after " + std::to_string(last_number_));
    if (frames_seen_ == 0 && h.number != 1) note("first frame is number " + std::to_string(h.number));
    if (h.seq < last_seq_)
      note("input seq went back from " + std::to_string(last_seq_) + " to " + std::to_string(h.seq));
    if (h.seq > seq_)
      note("frame says input seq " + std::to_string(h.seq) + " was applied, last sent " +
           std::to_string(seq_));
    if (h.width != cfg_.width || h.height != cfg_.height)
      note("frame is " + std::to_string(h.width) + "x" + std::to_string(h.height) + ", view is " +
           std::to_string(cfg_.width) + "x" + std::to_string(cfg_.height));
    const int want_format = cfg_.format == "png" ? 2 : 1;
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
  }

  // The next input goes out a random 0..gap ms after the frame that answered the last
  // one, so inputs land at random points of the server's render cycle.
  void schedule_input() {
    std::uniform_int_distribution<int> dist(0, int(cfg_.gap.count()));
    arm_timer(std::chrono::milliseconds(dist(rng_)));
  }

  void arm_timer(std::chrono::milliseconds after) {
    // A timer that already fired cannot be cancelled; the generation tells its
    // handler that it is stale.
    const std::uint64_t generation = ++timer_generation_;
    input_timer_.expires_after(after);
    input_timer_.async_wait([this, generation](beast::error_code ec) {
      if (!ec && generation == timer_generation_) on_input_timer();
    });
  }

  void on_input_timer() {
    if (closing_ || finished_) return;
    if (pending_) {
      if (phase_.measuring && sent_at_ >= phase_.measure_start) ++stats_.timeouts;
      pending_ = false;
    }
    send_input();
  }

  void send_input() {
    ++seq_;
    const bool odd = seq_ % 2 == 1;
    switch (cfg_.input) {
      case input_kind::key:
        // Release the key held before, then hold the other: the camera keeps
        // turning, so the server keeps rendering as a held key makes it.
        if (seq_ > 1)
          send(std::string(R"({"type":"key","code":")") + (odd ? "KeyL" : "KeyJ") + R"(","down":false})");
        send(std::string(R"({"type":"key","code":")") + (odd ? "KeyJ" : "KeyL") + R"(","down":true,"seq":)" +
             std::to_string(seq_) + "}");
        break;
      case input_kind::keys:
        send(std::string(R"({"type":"keys","down":[")") + (odd ? "KeyJ" : "KeyL") + R"("],"seq":)" +
             std::to_string(seq_) + "}");
        break;
      case input_kind::look:
        send(std::string(R"({"type":"look","dyaw":)") + (odd ? "0.5" : "-0.5") + R"(,"dpitch":0,"seq":)" +
             std::to_string(seq_) + "}");
        break;
    }
    sent_at_ = clock_type::now();
    pending_ = true;
    arm_timer(cfg_.input_timeout);
  }

  void send(std::string message) {
    if (closing_ && close_started_) return;
    queue_.push_back(std::move(message));
    if (!writing_) do_write();
  }

  void do_write() {
    writing_ = true;
    ws_.async_write(net::buffer(queue_.front()),
                    [this](beast::error_code ec, std::size_t n) { on_write(ec, n); });
  }

  void on_write(beast::error_code ec, std::size_t) {
    writing_ = false;
    if (ec) return fail(ec, "write");
    queue_.pop_front();
    if (!queue_.empty()) return do_write();
    if (closing_) do_close();
  }

  void do_close() {
    if (close_started_) return;
    close_started_ = true;
    ws_.async_close(websocket::close_code::normal, [this](beast::error_code ec) {
      if (ec) force_close();
    });
  }

  tcp::resolver resolver_;
  websocket::stream<beast::tcp_stream> ws_;
  net::steady_timer input_timer_;
  const run_config& cfg_;
  run_phase& phase_;
  std::mt19937 rng_;
  beast::flat_buffer buffer_;
  std::deque<std::string> queue_;
  std::string host_header_;
  std::string failure_;
  client_stats stats_;
  bool open_ = false;
  bool joined_ = false;
  bool writing_ = false;
  bool closing_ = false;
  bool close_started_ = false;
  bool pending_ = false;
  bool finished_ = false;
  std::uint32_t seq_ = 0;
  std::uint32_t last_seq_ = 0;
  std::uint32_t last_number_ = 0;
  std::uint64_t frames_seen_ = 0;
  std::uint64_t timer_generation_ = 0;
  clock_type::time_point sent_at_{};
};

// ---------------------------------------------------------------------------------
// One run: N clients for warm-up + S seconds.

struct run_result {
  run_plan plan;
  double seconds = 0;
  std::size_t samples = 0;
  double p50_ms = 0, p99_ms = 0, max_ms = 0;
  double fps_mean = 0, fps_min = 0;
  double render_ms = 0, encode_ms = 0, kib_per_frame = 0;
  std::uint64_t timeouts = 0;
  std::uint64_t server_errors = 0;
  double server_cpu = -1;  // cores' worth of CPU the started server used; -1 unknown
  double bench_cpu = 0;    // the same for this benchmark
  double other_cpu = -1;   // the same for every other process of the machine
  std::vector<std::string> notes;
  std::vector<std::string> failures;
};

// CPU seconds every core of the machine has been busy so far, from /proc/stat.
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

// CPU seconds (user + system) a process has used so far, from /proc; -1 if unknown.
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

double percentile(const std::vector<double>& sorted, double p) {
  if (sorted.empty()) return 0;
  // Nearest rank: the smallest sample with at least p of them at or below it.
  std::size_t rank = std::size_t(std::ceil(p * double(sorted.size())));
  rank = std::clamp<std::size_t>(rank, 1, sorted.size());
  return sorted[rank - 1];
}

run_result run_once(const run_plan& plan, const run_config& base, double warmup_s, double seconds_s,
                    pid_t server_pid) {
  run_config cfg = base;
  cfg.width = plan.width;
  cfg.height = plan.height;

  net::io_context ioc;
  run_phase phase;
  std::vector<std::unique_ptr<bench_client>> clients;
  for (int i = 0; i < plan.clients; ++i)
    clients.push_back(std::make_unique<bench_client>(ioc, cfg, phase, i));
  for (auto& c : clients) c->start();

  run_result result;
  result.plan = plan;
  net::steady_timer timer(ioc);
  const auto join_deadline = clock_type::now() + 15s;
  clock_type::time_point measure_end{};
  double server_cpu0 = -1, bench_cpu0 = 0, busy0 = -1;

  // Closes every client, then waits for them to finish; a server that never answers
  // the close must not hang the benchmark, so after 3 s the sockets are just closed.
  clock_type::time_point close_deadline{};
  std::function<void()> wait_closed = [&] {
    if (std::all_of(clients.begin(), clients.end(), [](auto& c) { return c->finished(); })) return;
    if (clock_type::now() > close_deadline) {
      for (auto& c : clients) c->force_close();
      return;
    }
    timer.expires_after(20ms);
    timer.async_wait([&](beast::error_code ec) {
      if (!ec) wait_closed();
    });
  };
  auto close_all = [&] {
    phase.stopping = true;
    for (auto& c : clients) c->close();
    close_deadline = clock_type::now() + 3s;
    wait_closed();
  };
  auto start_measuring = [&] {
    phase.measuring = true;
    phase.measure_start = clock_type::now();
    if (server_pid > 0) server_cpu0 = process_cpu_seconds(server_pid);
    bench_cpu0 = process_cpu_seconds(::getpid());
    busy0 = machine_busy_seconds();
    timer.expires_after(
        std::chrono::duration_cast<clock_type::duration>(std::chrono::duration<double>(seconds_s)));
    timer.async_wait([&](beast::error_code ec) {
      if (ec) return;
      phase.measuring = false;
      measure_end = clock_type::now();
      const double wall = std::chrono::duration<double>(measure_end - phase.measure_start).count();
      if (server_pid > 0 && server_cpu0 >= 0) {
        const double now_cpu = process_cpu_seconds(server_pid);
        if (now_cpu >= 0) result.server_cpu = (now_cpu - server_cpu0) / wall;
      }
      result.bench_cpu = (process_cpu_seconds(::getpid()) - bench_cpu0) / wall;
      // What neither used is load from elsewhere, which makes the numbers worse.
      if (busy0 >= 0 && (server_pid <= 0 || result.server_cpu >= 0))
        result.other_cpu = std::max(0.0, (machine_busy_seconds() - busy0) / wall - result.bench_cpu -
                                             std::max(0.0, result.server_cpu));
      close_all();
    });
  };
  // Poll until every client has joined and seen a frame, then warm up, then measure.
  std::function<void()> wait_joined = [&] {
    const bool all_ready = std::all_of(clients.begin(), clients.end(), [](auto& c) { return c->ready(); });
    const bool any_failed =
        std::any_of(clients.begin(), clients.end(), [](auto& c) { return !c->failure_text().empty(); });
    if (all_ready) {
      timer.expires_after(
          std::chrono::duration_cast<clock_type::duration>(std::chrono::duration<double>(warmup_s)));
      timer.async_wait([&](beast::error_code ec) {
        if (!ec) start_measuring();
      });
      return;
    }
    if (any_failed || clock_type::now() > join_deadline) {
      result.failures.push_back(any_failed ? "a client failed while joining"
                                           : "not every client joined and got a frame within 15 s");
      return close_all();
    }
    timer.expires_after(20ms);
    timer.async_wait([&](beast::error_code ec) {
      if (!ec) wait_joined();
    });
  };
  wait_joined();
  ioc.run();

  std::vector<double> all;
  std::vector<double> fps;
  std::uint64_t frames = 0, bytes = 0, render_us = 0, encode_us = 0;
  result.seconds = measure_end > phase.measure_start
                       ? std::chrono::duration<double>(measure_end - phase.measure_start).count()
                       : 0;
  for (std::size_t i = 0; i < clients.size(); ++i) {
    const auto& c = *clients[i];
    const auto& s = c.stats();
    all.insert(all.end(), s.latencies_ms.begin(), s.latencies_ms.end());
    if (result.seconds > 0) fps.push_back(double(s.frames) / result.seconds);
    frames += s.frames;
    bytes += s.bytes;
    render_us += s.render_us;
    encode_us += s.encode_us;
    result.timeouts += s.timeouts;
    result.server_errors += s.server_errors;
    for (const auto& n : s.notes) result.notes.push_back("client " + std::to_string(i) + ": " + n);
    if (!c.failure_text().empty())
      result.failures.push_back("client " + std::to_string(i) + ": " + c.failure_text() +
                                (c.ready() ? "" : " (before its first frame)"));
    else if (!c.ready())
      result.failures.push_back("client " + std::to_string(i) + ": never got welcome and a frame");
  }
  std::sort(all.begin(), all.end());
  result.samples = all.size();
  result.p50_ms = percentile(all, 0.50);
  result.p99_ms = percentile(all, 0.99);
  result.max_ms = all.empty() ? 0 : all.back();
  if (!fps.empty()) {
    double sum = 0;
    for (double f : fps) sum += f;
    result.fps_mean = sum / double(fps.size());
    result.fps_min = *std::min_element(fps.begin(), fps.end());
  }
  if (frames) {
    result.render_ms = double(render_us) / double(frames) / 1000.0;
    result.encode_ms = double(encode_us) / double(frames) / 1000.0;
    result.kib_per_frame = double(bytes) / double(frames) / 1024.0;
  }
  return result;
}

// ---------------------------------------------------------------------------------
// Output.

std::string fmt(const char* f, double v) {
  char buf[64];
  std::snprintf(buf, sizeof buf, f, v);
  return buf;
}

void print_table_header() {
  std::printf("%7s  %-9s  %7s  %7s  %7s  %7s  %8s  %7s  %9s  %9s  %9s  %8s  %7s  %9s  %9s\n", "clients",
              "size", "samples", "p50 ms", "p99 ms", "max ms", "fps mean", "fps min", "render ms",
              "encode ms", "KiB/frame", "timeouts", "srv cpu", "bench cpu", "other cpu");
}

void print_table_row(const run_result& r) {
  const std::string size = std::to_string(r.plan.width) + "x" + std::to_string(r.plan.height);
  const std::string server_cpu = r.server_cpu < 0 ? "-" : fmt("%.0f%%", 100 * r.server_cpu);
  const std::string other_cpu = r.other_cpu < 0 ? "-" : fmt("%.0f%%", 100 * r.other_cpu);
  std::printf(
      "%7d  %-9s  %7zu  %7.1f  %7.1f  %7.1f  %8.1f  %7.1f  %9.2f  %9.2f  %9.1f  %8llu  %7s  %8.0f%%  %9s\n",
      r.plan.clients, size.c_str(), r.samples, r.p50_ms, r.p99_ms, r.max_ms, r.fps_mean, r.fps_min,
      r.render_ms, r.encode_ms, r.kib_per_frame, static_cast<unsigned long long>(r.timeouts),
      server_cpu.c_str(), 100 * r.bench_cpu, other_cpu.c_str());
  std::fflush(stdout);
}

const char* csv_header =
    "clients,width,height,input,seconds,samples,p50_ms,p99_ms,max_ms,fps_mean,fps_min,render_ms,encode_ms,"
    "kib_per_frame,timeouts,server_errors,server_cpu,bench_cpu,other_cpu,notes,failures";

std::string csv_line(const run_result& r, const std::string& input) {
  std::ostringstream o;
  o << r.plan.clients << ',' << r.plan.width << ',' << r.plan.height << ',' << input << ','
    << fmt("%.2f", r.seconds) << ',' << r.samples << ',' << fmt("%.2f", r.p50_ms) << ','
    << fmt("%.2f", r.p99_ms) << ',' << fmt("%.2f", r.max_ms) << ',' << fmt("%.2f", r.fps_mean) << ','
    << fmt("%.2f", r.fps_min) << ',' << fmt("%.3f", r.render_ms) << ',' << fmt("%.3f", r.encode_ms) << ','
    << fmt("%.1f", r.kib_per_frame) << ',' << r.timeouts << ',' << r.server_errors << ','
    << (r.server_cpu < 0 ? std::string() : fmt("%.2f", r.server_cpu)) << ',' << fmt("%.2f", r.bench_cpu)
    << ',' << (r.other_cpu < 0 ? std::string() : fmt("%.2f", r.other_cpu)) << ',' << r.notes.size() << ','
    << r.failures.size();
  return o.str();
}

// The issue's targets, checked against the runs that measured them.
void print_targets(const std::vector<run_result>& results) {
  std::printf("\ntargets (issue):\n");
  bool any = false;
  for (const auto& r : results) {
    if (r.plan.clients == 1 && r.plan.width == 1280 && r.plan.height == 720 && r.samples) {
      std::printf("  1 client 1280x720: p50 %.1f ms <= 30: %s; p99 %.1f ms <= 60: %s\n", r.p50_ms,
                  r.p50_ms <= 30 ? "yes" : "NO", r.p99_ms, r.p99_ms <= 60 ? "yes" : "NO");
      any = true;
    }
    if (r.plan.clients == 4 && r.plan.width == 640 && r.plan.height == 360 && r.seconds > 0) {
      std::printf("  4 clients 640x360: slowest client %.1f fps >= 30: %s\n", r.fps_min,
                  r.fps_min >= 30 ? "yes" : "NO");
      any = true;
    }
  }
  if (!any) std::printf("  (no run of 1 client at 1280x720 or 4 clients at 640x360)\n");
}

int run(int argc, char** argv) {
  options o;
  CLI::App app{"roomcast-latency: input-to-frame latency and frames per second of a roomcast server"};
  auto* clients_opt =
      app.add_option("--clients", o.clients, "comma-separated client counts (default 1,2,4,8)");
  auto* size_opt = app.add_option("--size", o.sizes, "comma-separated view sizes WxH (default 1280x720)");
  app.add_option("--seconds", o.seconds, "measured seconds per run (default 10)")
      ->check(CLI::Range(0.5, 3600.0));
  app.add_option("--warmup", o.warmup, "unmeasured seconds before each run (default 1)")
      ->check(CLI::Range(0.0, 60.0));
  app.add_option("--input", o.input,
                 "input message: key (KeyJ/KeyL held alternately), keys, or look (default key)");
  app.add_option("--gap", o.gap_ms, "max random pause in ms before the next input (default 50)")
      ->check(CLI::Range(0, 10000));
  app.add_option("--timeout-ms", o.timeout_ms,
                 "an input unanswered this long counts as a timeout (default 2000)")
      ->check(CLI::Range(50, 60000));
  app.add_option("--format", o.format, "frame format: jpeg or png (default jpeg)")
      ->check(CLI::IsMember({"jpeg", "png"}));
  app.add_option("--quality", o.quality, "JPEG quality (default 75)")->check(CLI::Range(1, 100));
  app.add_option("--max-fps", o.max_fps, "max_fps asked in the view message (default 60)")
      ->check(CLI::Range(1, 120));
  app.add_option("--server", o.server,
                 "roomcast binary to start (default: found beside this build, build/release, build/server)");
  app.add_option("--levels", o.levels, "levels folder for the started server")->capture_default_str();
  app.add_option("--level", o.level, "level to start with (default \"default\")");
  app.add_option("--web", o.web, "web folder for the started server")->capture_default_str();
  app.add_option("--server-threads", o.server_threads, "--threads for the started server");
  app.add_option("--server-log", o.server_log,
                 "where the started server's output goes (default /tmp/roomcast-latency-PID.log)");
  app.add_option("--url", o.url, "use a running server: ws://127.0.0.1:PORT/ws (with --token)");
  app.add_option("--token", o.token, "editor token (with --url; for a started server, passed as --token)");
  app.add_option("--session", o.session, "session to join with --url (default lobby)");
  app.add_option("--csv", o.csv, "also append the CSV lines to this file");
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    return app.exit(e);
  }
  o.plan_given = clients_opt->count() > 0 || size_opt->count() > 0;

  try {
    const std::vector<run_plan> plan = make_plan(o);
    run_config cfg;
    cfg.input = parse_input(o.input);
    cfg.format = o.format;
    cfg.quality = o.quality;
    cfg.max_fps = o.max_fps;
    cfg.gap = std::chrono::milliseconds(o.gap_ms);
    cfg.input_timeout = std::chrono::milliseconds(o.timeout_ms);

    std::unique_ptr<server_process> server;
    std::string server_note;
    if (!o.url.empty()) {
      cfg.where = parse_ws_url(o.url);
      cfg.where.token = o.token;
      cfg.where.session = o.session;
      server_note = "server at " + o.url;
    } else {
      const std::string binary = o.server.empty() ? find_server_binary() : o.server;
      const std::string port = std::to_string(free_loopback_port());
      std::vector<std::string> args{"--host", "127.0.0.1", "--port", port,    "--levels",
                                    o.levels, "--level",   o.level,  "--web", o.web};
      if (!o.token.empty()) args.insert(args.end(), {"--token", o.token});
      if (o.server_threads) args.insert(args.end(), {"--threads", std::to_string(*o.server_threads)});
      const std::string log = o.server_log.empty()
                                  ? "/tmp/roomcast-latency-" + std::to_string(::getpid()) + ".log"
                                  : o.server_log;
      server = std::make_unique<server_process>(binary, args, log);
      cfg.where = server->wait_ready(30s);
      server_note = "started " + binary + " (pid " + std::to_string(server->pid()) + ", log " + log + ")";
    }

    std::printf("roomcast-latency: %s\n", server_note.c_str());
    std::printf(
        "ws://%s:%s%s session %s; input %s, gap 0..%d ms; view %s q%d max_fps %d; %.0f s warm-up + %g s per "
        "run; %u cores\n\n",
        cfg.where.host.c_str(), cfg.where.port.c_str(), cfg.where.path.c_str(), cfg.where.session.c_str(),
        o.input.c_str(), o.gap_ms, o.format.c_str(), o.quality, o.max_fps, o.warmup, o.seconds,
        std::thread::hardware_concurrency());
    print_table_header();

    std::vector<run_result> results;
    for (const auto& p : plan) {
      if (server && !server->running())
        throw failure{"the server exited; its output:\n" + server->tail_of_log()};
      results.push_back(run_once(p, cfg, o.warmup, o.seconds, server ? server->pid() : 0));
      print_table_row(results.back());
      // Let the server see the old connections go before the next run joins.
      std::this_thread::sleep_for(500ms);
    }

    bool any_notes = false;
    for (const auto& r : results) {
      if (r.notes.empty() && r.failures.empty() && !r.server_errors) continue;
      if (!any_notes) std::printf("\nnotes:\n");
      any_notes = true;
      std::printf("  %d clients %dx%d:\n", r.plan.clients, r.plan.width, r.plan.height);
      for (const auto& f : r.failures) std::printf("    FAILED %s\n", f.c_str());
      for (const auto& n : r.notes) std::printf("    %s\n", n.c_str());
    }

    std::printf("\n%s\n", csv_header);
    std::ofstream csv;
    if (!o.csv.empty()) {
      const bool fresh = !fs::exists(o.csv) || fs::file_size(o.csv) == 0;
      csv.open(o.csv, std::ios::app);
      if (fresh) csv << csv_header << "\n";
    }
    for (const auto& r : results) {
      std::printf("%s\n", csv_line(r, o.input).c_str());
      if (csv) csv << csv_line(r, o.input) << "\n";
    }
    print_targets(results);

    const bool measured = std::any_of(results.begin(), results.end(), [](auto& r) { return r.samples > 0; });
    if (server && !server->running()) {
      std::fprintf(stderr, "roomcast-latency: the server exited during the runs; its output:\n%s",
                   server->tail_of_log().c_str());
      return 1;
    }
    return measured ? 0 : 1;
  } catch (const failure& f) {
    std::fprintf(stderr, "roomcast-latency: %s\n", f.message.c_str());
    return 2;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "roomcast-latency: %s\n", e.what());
    return 2;
  }
}

}  // namespace
}  // namespace roomcast::bench

int main(int argc, char** argv) {
  return roomcast::bench::run(argc, argv);
}
