#include "server/session/metrics.hpp"

#include <cmath>
#include <cstdio>

namespace roomcast::server {
namespace {

std::string format_double(double v) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.9g", v);
  return buf;
}

void write_metric(std::string& out, std::string_view name, std::string_view type, std::string_view help,
                  std::string value) {
  out.append("# HELP ").append(name).append(" ").append(help).append("\n");
  out.append("# TYPE ").append(name).append(" ").append(type).append("\n");
  out.append(name).append(" ").append(value).append("\n");
}

}  // namespace

void histogram::observe(double seconds) {
  if (!(seconds >= 0)) seconds = 0;
  std::size_t i = 0;
  while (i < bounds.size() && seconds > bounds[i]) ++i;
  buckets_[i].fetch_add(1, std::memory_order_relaxed);
  sum_ns_.fetch_add(std::uint64_t(std::llround(seconds * 1e9)), std::memory_order_relaxed);
}

void histogram::write(std::string& out, std::string_view name, std::string_view help) const {
  out.append("# HELP ").append(name).append(" ").append(help).append("\n");
  out.append("# TYPE ").append(name).append(" histogram\n");
  std::uint64_t cumulative = 0;
  for (std::size_t i = 0; i <= bounds.size(); ++i) {
    cumulative += buckets_[i].load(std::memory_order_relaxed);
    const std::string le = i < bounds.size() ? format_double(bounds[i]) : "+Inf";
    out.append(name).append("_bucket{le=\"").append(le).append("\"} ");
    out.append(std::to_string(cumulative)).append("\n");
  }
  const double sum = double(sum_ns_.load(std::memory_order_relaxed)) / 1e9;
  out.append(name).append("_sum ").append(format_double(sum)).append("\n");
  out.append(name).append("_count ").append(std::to_string(cumulative)).append("\n");
}

std::string metrics::exposition() const {
  std::string out;
  if (!node.empty()) {
    out.append("# HELP roomcast_node_info This server's node id (--node-id).\n");
    out.append("# TYPE roomcast_node_info gauge\n");
    out.append("roomcast_node_info{node=\"").append(node).append("\"} 1\n");
  }
  write_metric(out, "roomcast_sessions", "gauge", "Shared level sessions.", std::to_string(sessions.load()));
  write_metric(out, "roomcast_clients", "gauge", "Open WebSocket connections.",
               std::to_string(clients.load()));
  write_metric(out, "roomcast_frames_sent_total", "counter", "Frames sent to clients.",
               std::to_string(frames_sent.load()));
  write_metric(out, "roomcast_frames_replaced_total", "counter",
               "Frames rendered and then replaced by a newer one before being sent.",
               std::to_string(frames_replaced.load()));
  write_metric(out, "roomcast_messages_rate_limited_total", "counter",
               "Client messages dropped for going over the message rate.",
               std::to_string(messages_rate_limited.load()));
  write_metric(out, "roomcast_sessions_read_only_total", "counter",
               "Sessions whose editing was turned off because their state could not be written.",
               std::to_string(sessions_read_only.load()));
  write_metric(out, "roomcast_bytes_sent_total", "counter", "WebSocket payload bytes sent.",
               std::to_string(bytes_sent.load()));
  write_metric(out, "roomcast_ws_messages_received_total", "counter", "WebSocket messages received.",
               std::to_string(ws_messages_received.load()));
  write_metric(out, "roomcast_http_requests_total", "counter", "HTTP requests served.",
               std::to_string(http_requests.load()));
  render_seconds.write(out, "roomcast_render_seconds", "Time to rasterize one frame.");
  encode_seconds.write(out, "roomcast_encode_seconds", "Time to encode one frame.");
  shadow_lag_seconds.write(out, "roomcast_shadow_lag_seconds",
                           "Time from an edit to the first frame drawn with its shadows.");
  return out;
}

}  // namespace roomcast::server
