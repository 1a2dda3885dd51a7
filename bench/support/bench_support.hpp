#pragma once

// Small things the WebSocket load tools (roomcast-latency, roomcast-soak) share:
// argument parsing, numbers as text, the clock, JSON look-ups, percentiles, and
// what /proc says about CPU and memory.

#include <sys/types.h>

#include <array>
#include <chrono>
#include <functional>
#include <optional>
#include <string>
#include <string_view>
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

// The body of a tool's main: its exit code, or 2 with "TOOL: why" on stderr when
// it throws (bad arguments, a server that does not start).
int run_tool(const char* tool, const std::function<int()>& body);

// printf of one number.
std::string fmt(const char* f, double v);

// ---------------------------------------------------------------------------------
// The clock of every measurement.

using clock_type = std::chrono::steady_clock;

double seconds_between(clock_type::time_point a, clock_type::time_point b);
// A number of seconds as the clock's duration.
clock_type::duration seconds_of(double seconds);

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
// The 1, 5 and 15 minute load averages; -1 each if unknown.
std::array<double, 3> load_average();

// The CPU used over a stretch of time, in cores' worth (1 = one core busy all the
// time): the server's, this tool's, and every other process's of the machine,
// which makes the figures worse. -1 where unknown.
struct cpu_use {
  double server = -1;
  double bench = 0;
  double other = -1;
};

class cpu_meter {
 public:
  // Starts the stretch; `server` is 0 when the server is not a process this tool
  // knows, and then all it used counts as other.
  void start(pid_t server);
  cpu_use stop(double wall_seconds) const;

 private:
  pid_t server_ = 0;
  double server0_ = -1;
  double bench0_ = 0;
  double busy0_ = -1;
};

// Nearest rank: the smallest sample with at least p of them at or below it.
double percentile(const std::vector<double>& sorted, double p);

}  // namespace roomcast::bench
