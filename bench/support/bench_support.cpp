#include "bench/support/bench_support.hpp"

#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <iterator>
#include <sstream>

namespace roomcast::bench {

namespace json = boost::json;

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

int run_tool(const char* tool, const std::function<int()>& body) {
  try {
    return body();
  } catch (const failure& f) {
    std::fprintf(stderr, "%s: %s\n", tool, f.message.c_str());
  } catch (const std::exception& e) {
    std::fprintf(stderr, "%s: %s\n", tool, e.what());
  }
  return 2;
}

std::string fmt(const char* f, double v) {
  char buf[64];
  std::snprintf(buf, sizeof buf, f, v);
  return buf;
}

// ---------------------------------------------------------------------------------
// The clock.

double seconds_between(clock_type::time_point a, clock_type::time_point b) {
  return std::chrono::duration<double>(b - a).count();
}

clock_type::duration seconds_of(double seconds) {
  return std::chrono::duration_cast<clock_type::duration>(std::chrono::duration<double>(seconds));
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

std::array<double, 3> load_average() {
  std::array<double, 3> l{-1, -1, -1};
  std::ifstream in("/proc/loadavg");
  in >> l[0] >> l[1] >> l[2];
  return l;
}

void cpu_meter::start(pid_t server) {
  server_ = server;
  server0_ = server > 0 ? process_cpu_seconds(server) : -1;
  bench0_ = process_cpu_seconds(::getpid());
  busy0_ = machine_busy_seconds();
}

cpu_use cpu_meter::stop(double wall_seconds) const {
  cpu_use use;
  if (server_ > 0 && server0_ >= 0) {
    const double now = process_cpu_seconds(server_);
    if (now >= 0) use.server = (now - server0_) / wall_seconds;
  }
  use.bench = (process_cpu_seconds(::getpid()) - bench0_) / wall_seconds;
  // What neither used is load from elsewhere, which makes the numbers worse.
  if (busy0_ >= 0 && (server_ <= 0 || use.server >= 0))
    use.other = std::max(
        0.0, (machine_busy_seconds() - busy0_) / wall_seconds - use.bench - std::max(0.0, use.server));
  return use;
}

double percentile(const std::vector<double>& sorted, double p) {
  if (sorted.empty()) return 0;
  std::size_t rank = std::size_t(std::ceil(p * double(sorted.size())));
  rank = std::clamp<std::size_t>(rank, 1, sorted.size());
  return sorted[rank - 1];
}

}  // namespace roomcast::bench
