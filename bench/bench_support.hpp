#pragma once

// What the WebSocket load tools (roomcast-latency, roomcast-soak) share: argument
// parsing, the server they start and its links, the frame header of protocol v1
// and its checks, and what /proc says about CPU and memory.

#include <sys/types.h>

#include <array>
#include <chrono>
#include <condition_variable>
#include <cstdint>
#include <functional>
#include <mutex>
#include <optional>
#include <string>
#include <thread>
#include <utility>
#include <vector>

#include <boost/json.hpp>

namespace roomcast::bench {

// A reason to stop: bad arguments, a server that does not start.
struct failure {
  std::string message;
};

std::vector<std::string> split(const std::string& text, char sep);
int parse_int(const std::string& s, int lo, int hi, const std::string& what);
// WxH, 16..3840 x 16..2160.
std::pair<int, int> parse_size(const std::string& text);

// printf of one number.
std::string fmt(const char* f, double v);

// ---------------------------------------------------------------------------------
// Where the server is.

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
// The value of `name` in the query string of `link`, decoded; "" if absent.
std::string query_param(const std::string& link, const std::string& name);

// The roomcast binary: the one of the same build tree as this tool, then
// build/release, then build/server. `hint` ends the message when none exists.
std::string find_server_binary(const std::string& hint = "build it or pass --server PATH");
unsigned short free_loopback_port();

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

// ---------------------------------------------------------------------------------
// Frames (protocol v1, "Frames").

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

inline constexpr std::size_t frame_header_size = 28;

std::uint32_t le32(const unsigned char* p);
std::uint16_t le16(const unsigned char* p);
// The header of a binary message, or nothing if it has no RCF1 header.
std::optional<frame_header> parse_frame_header(const unsigned char* p, std::size_t size);

// Checks each frame of one connection against the one before and what the
// client asked: frame numbers from 1 and increasing, input seq not going back nor
// ahead of the last sent, the view's size and format, zero reserved bytes, a
// complete JPEG or a PNG signature. Each problem goes to `note`.
class frame_checker {
 public:
  // `format` is the view's: "jpeg" or "png".
  void check(const frame_header& h, const unsigned char* image, std::size_t size, std::uint32_t last_sent_seq,
             int width, int height, const std::string& format, const std::function<void(std::string)>& note);

 private:
  std::uint64_t checked_ = 0;
  std::uint32_t last_seq_ = 0;
  std::uint32_t last_number_ = 0;
};

// ---------------------------------------------------------------------------------
// JSON helpers.

std::optional<double> json_number(const boost::json::value* v);
std::optional<std::array<double, 3>> json_vec3(const boost::json::value* v);
// The string at `key`, or "" when it is absent or not a string.
std::string json_string(const boost::json::object& o, std::string_view key);

// ---------------------------------------------------------------------------------
// What /proc says.

// CPU seconds every core of the machine has been busy so far, from /proc/stat.
double machine_busy_seconds();
// CPU seconds (user + system) a process has used so far; -1 if unknown.
double process_cpu_seconds(pid_t pid);
// A "kB" field of /proc/PID/status (VmRSS, VmHWM, ...) in KiB; -1 if unknown.
long long process_status_kib(pid_t pid, const std::string& field);

// Nearest rank: the smallest sample with at least p of them at or below it.
double percentile(const std::vector<double>& sorted, double p);

}  // namespace roomcast::bench
