#pragma once

// A participant for tests over real WebSockets: joins, sends edits, reads
// what the server sends (acking every frame so that more come), keeps the
// newest frame and the text messages it skipped.

#include <algorithm>
#include <chrono>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include <boost/json.hpp>

#include "renderer/image.hpp"
#include "renderer/image_io.hpp"
#include "server/stream/frame_header.hpp"
#include "tests/e2e/server_test_support.hpp"

namespace roomcast::test {

namespace json = boost::json;
using namespace std::chrono_literals;

inline std::string text(const json::object& o, std::string_view key) {
  const json::value* v = o.if_contains(key);
  return v && v->is_string() ? std::string(v->as_string()) : std::string();
}

class peer {
 public:
  explicit peer(std::uint16_t port) : ws_(port) {}

  // hello; the client id from welcome, or "" when none came.
  std::string join(const std::string& token, const std::string& name, const std::string& session = "lobby",
                   const std::string& resume = {}) {
    json::object hello{{"type", "hello"}, {"protocol", 1}, {"session", session}, {"token", token},
                       {"name", name},    {"width", 64},   {"height", 48}};
    if (!resume.empty()) hello["resume"] = resume;
    ws_.send(json::serialize(hello));
    auto w = next("welcome");
    welcome = w ? *w : json::object{};
    return text(welcome, "client_id");
  }

  void send(const json::object& o) { ws_.send(json::serialize(o)); }
  void send_raw(const std::string& text) { ws_.send(text); }
  void edit(std::string_view op_json, int seq) {
    json::object o = json::parse(op_json).as_object();
    o["type"] = "edit";
    o["seq"] = seq;
    send(o);
  }

  // The next text message of `type`; other texts on the way land in `skipped`.
  std::optional<json::object> next(std::string_view type, std::chrono::milliseconds timeout = long_wait) {
    const auto deadline = std::chrono::steady_clock::now() + timeout;
    for (;;) {
      const auto left =
          std::chrono::duration_cast<std::chrono::milliseconds>(deadline - std::chrono::steady_clock::now());
      if (left.count() <= 0) return std::nullopt;
      auto o = take(left);
      if (!o) return std::nullopt;
      if (o->empty()) continue;  // a frame
      if (text(*o, "type") == type) return o;
      skipped.push_back(std::move(*o));
    }
  }

  // The next text message, whatever its type (frames are acked on the way).
  std::optional<json::object> next_text(std::chrono::milliseconds timeout = long_wait) {
    const auto deadline = std::chrono::steady_clock::now() + timeout;
    for (;;) {
      const auto left =
          std::chrono::duration_cast<std::chrono::milliseconds>(deadline - std::chrono::steady_clock::now());
      if (left.count() <= 0) return std::nullopt;
      auto o = take(left);
      if (!o) return std::nullopt;
      if (!o->empty()) return o;
    }
  }

  // Reads until nothing has come for `quiet`; the mean brightness (0..255)
  // of the newest frame then, or a negative value without any frame.
  double settled_brightness(std::chrono::milliseconds quiet = 600ms) {
    auto img = settled_frame(quiet);
    if (!img) return -1;
    double sum = 0;
    for (std::size_t i = 0; i < img->rgba.size(); i += 4)
      sum += img->rgba[i] + img->rgba[i + 1] + img->rgba[i + 2];
    return sum / (3.0 * double(img->pixel_count()));
  }

  // Reads until nothing has come for `quiet`; the newest frame then.
  std::optional<render::image> settled_frame(std::chrono::milliseconds quiet = 600ms) {
    while (auto o = take(quiet))
      if (!o->empty()) skipped.push_back(std::move(*o));
    const auto* bytes = reinterpret_cast<const std::uint8_t*>(last_frame_.data());
    auto img = render::decode_jpeg({bytes, last_frame_.size()});
    if (!img) return std::nullopt;
    return std::move(*img);
  }

  // How many frames arrive in `period`.
  int frames_within(std::chrono::milliseconds period) {
    const auto end = std::chrono::steady_clock::now() + period;
    int n = 0;
    for (;;) {
      const auto left =
          std::chrono::duration_cast<std::chrono::milliseconds>(end - std::chrono::steady_clock::now());
      if (left.count() <= 0) return n;
      auto o = take(left);
      if (!o) return n;
      if (o->empty())
        ++n;
      else
        skipped.push_back(std::move(*o));
    }
  }

  bool skipped_a(std::string_view type) const {
    return std::any_of(skipped.begin(), skipped.end(),
                       [&](const json::object& o) { return text(o, "type") == type; });
  }

  // Waits for the server to close the connection; its close code.
  std::optional<std::uint16_t> wait_closed() { return ws_.wait_closed(); }
  std::string close_reason() { return ws_.close_reason(); }
  void close() { ws_.close(); }

  json::object welcome;
  std::vector<json::object> skipped;

 private:
  // One message: a text as an object, a frame (acked) as an empty object.
  std::optional<json::object> take(std::chrono::milliseconds timeout) {
    auto m = ws_.next(timeout);
    if (!m) return std::nullopt;
    if (m->binary) {
      const auto* bytes = reinterpret_cast<const std::uint8_t*>(m->data.data());
      auto h = server::read_frame_header({bytes, m->data.size()});
      if (h) {
        ws_.ack(h->frame);
        last_frame_ = m->data.substr(server::header_bytes(*h));
      }
      return json::object{};
    }
    boost::system::error_code ec;
    json::value v = json::parse(m->data, ec);
    return !ec && v.is_object() ? v.as_object() : json::object{{"type", "unparsable"}};
  }

  ws_client ws_;
  std::string last_frame_;
};

}  // namespace roomcast::test
