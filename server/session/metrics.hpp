#pragma once

#include <array>
#include <atomic>
#include <cstdint>
#include <string>
#include <string_view>

namespace roomcast::server {

// A Prometheus histogram of durations in seconds, updated from any thread.
class histogram {
 public:
  static constexpr std::array<double, 10> bounds{0.001, 0.0025, 0.005, 0.01, 0.025,
                                                 0.05,  0.1,    0.25,  0.5,  1.0};
  void observe(double seconds);
  // The _bucket, _sum and _count lines, with HELP and TYPE.
  void write(std::string& out, std::string_view name, std::string_view help) const;

 private:
  std::array<std::atomic<std::uint64_t>, bounds.size() + 1> buckets_{};  // the last one is +Inf
  std::atomic<std::uint64_t> sum_ns_{0};
};

// The server's counters and gauges, shared by every part; lives as long as the server.
struct metrics {
  std::atomic<std::int64_t> sessions{0};
  std::atomic<std::int64_t> clients{0};  // open WebSocket connections
  std::atomic<std::uint64_t> frames_sent{0};
  std::atomic<std::uint64_t> frames_replaced{0};        // rendered, then replaced by a newer one unsent
  std::atomic<std::uint64_t> messages_rate_limited{0};  // dropped: over a client's message rate
  std::atomic<std::uint64_t> sessions_read_only{0};     // editing turned off: state could not be written
  std::atomic<std::uint64_t> bytes_sent{0};             // WebSocket payload bytes, text and binary
  std::atomic<std::uint64_t> ws_messages_received{0};
  std::atomic<std::uint64_t> http_requests{0};
  histogram render_seconds;
  histogram encode_seconds;
  histogram shadow_lag_seconds;  // an edit to the first frame with its shadows
  // The server's node id (--node-id), exposed as roomcast_node_info{node="..."} 1
  // when set; set before the first connection, read-only after. Its characters
  // (A-Z a-z 0-9 . _ -) need no escaping in a label.
  std::string node;

  // Prometheus text exposition format 0.0.4.
  std::string exposition() const;
};

}  // namespace roomcast::server
