#pragma once

#include <chrono>
#include <condition_variable>
#include <cstdint>
#include <deque>
#include <filesystem>
#include <functional>
#include <map>
#include <memory>
#include <mutex>
#include <optional>
#include <span>
#include <string>
#include <thread>
#include <vector>

#include <boost/asio/executor_work_guard.hpp>
#include <boost/asio/io_context.hpp>
#include <boost/beast/core/flat_buffer.hpp>
#include <boost/beast/websocket/stream.hpp>
#include <boost/json/object.hpp>

#include "server/net/flex_stream.hpp"
#include "server/server.hpp"
#include "server/stream/frame_header.hpp"
#include "tests/test_support.hpp"

namespace roomcast::test {

using namespace std::chrono_literals;

// Generous: the tests must pass on a loaded two-core machine.
inline constexpr std::chrono::milliseconds long_wait = 20s;

// What a page that decodes the video stream lists in hello.formats.
inline const std::vector<std::string> video_formats{"h264", "jpeg"};

// A binary message's bytes, as the frame parsers take them.
inline std::span<const std::uint8_t> bytes_of(const std::string& s) {
  return {reinterpret_cast<const std::uint8_t*>(s.data()), s.size()};
}

// How a test client speaks TLS: the CA it trusts and the name it asks for
// (SNI) and checks in the server's certificate.
struct tls_client {
  std::filesystem::path ca_file;
  std::string host = "localhost";
};

// A TCP connection to 127.0.0.1:port, over TLS (handshake done) when `tls`.
server::flex_stream connect_stream(boost::asio::io_context& ioc, std::uint16_t port,
                                   const std::optional<tls_client>& tls);

// A WebSocket client for tests: connects in the constructor, then reads on
// its own thread into a queue the test takes messages from with a timeout.
class ws_client {
 public:
  struct message {
    bool binary = false;
    std::string data;
  };

  // With `tls`, WSS: the handshake checks the certificate. `target` is the
  // upgrade request's ("/ws?session=NAME" as the page asks, for a proxy).
  explicit ws_client(std::uint16_t port, const std::optional<tls_client>& tls = std::nullopt,
                     const std::string& target = "/ws");
  ~ws_client();
  ws_client(const ws_client&) = delete;
  ws_client& operator=(const ws_client&) = delete;

  void send(std::string text);
  void send_binary(std::string bytes);
  // The next message, or none when the timeout passes or the connection closed.
  std::optional<message> next(std::chrono::milliseconds timeout = long_wait);
  // The next text message of this type, skipping (and counting) frames and other types.
  std::optional<boost::json::object> next_of_type(std::string_view type,
                                                  std::chrono::milliseconds timeout = long_wait);
  // The next frame: its header and the image bytes after it.
  struct frame {
    server::frame_header header;
    std::string image;
  };
  std::optional<frame> next_frame(std::chrono::milliseconds timeout = long_wait);
  // Waits for the server to close; the close code, or none on timeout.
  std::optional<std::uint16_t> wait_closed(std::chrono::milliseconds timeout = long_wait);
  // The reason the server sent with its close (after wait_closed).
  std::string close_reason();
  // Closes from this side with the close handshake.
  void close();

  // hello with the given token and a small view (and the formats it takes,
  // when not empty); the welcome message.
  std::optional<boost::json::object> join(const std::string& token, int width = 64, int height = 48,
                                          const std::string& session = "lobby",
                                          const std::vector<std::string>& formats = {});
  void ack(std::uint32_t frame);

 private:
  void do_read();
  void do_write();

  boost::asio::io_context ioc_;
  boost::asio::executor_work_guard<boost::asio::io_context::executor_type> work_;
  boost::beast::websocket::stream<server::flex_stream> ws_;
  boost::beast::flat_buffer buffer_;
  std::deque<std::pair<bool, std::string>> writes_;  // (binary, payload)
  bool writing_ = false;
  std::thread thread_;

  std::mutex mutex_;
  std::condition_variable cv_;
  std::deque<message> received_;
  bool closed_ = false;
  std::uint16_t close_code_ = 0;
  std::string close_reason_;
};

struct http_reply {
  int status = 0;
  std::string content_type;
  std::string content_length;
  std::string body;
  std::map<std::string, std::string> fields;  // every header, by its lower-case name
  // A header's value, or "" when the answer has none.
  std::string field(const std::string& lower_case_name) const {
    const auto it = fields.find(lower_case_name);
    return it == fields.end() ? std::string() : it->second;
  }
};
// One request on a fresh connection; `target` is sent exactly as given.
http_reply http_request(std::uint16_t port, const std::string& target, const std::string& method = "GET",
                        const std::string& extra_header = {});

// A request with a body and, unless empty, "Authorization: Bearer <token>".
http_reply http_call(std::uint16_t port, const std::string& method, const std::string& target,
                     const std::string& body, const std::string& bearer);

// A small level in a temporary folder: a 1 m cube at the origin seen from
// (0, 0.5, 3), optionally a sprite walking to and fro, and a web folder.
struct tiny_site {
  explicit tiny_site(bool moving_sprite = false);
  temp_dir dir;
  std::filesystem::path levels() const { return dir.path() / "levels"; }
  std::filesystem::path web() const { return dir.path() / "web"; }
};

// A server for one test, on a free port, with small default frames.
class test_server {
 public:
  // `levels` holds default.json; `web` is served.
  // `adjust` may change the options (limits) before the server starts.
  test_server(const std::filesystem::path& levels, const std::filesystem::path& web,
              const std::function<void(server::server_options&)>& adjust = {});
  explicit test_server(const tiny_site& site, const std::function<void(server::server_options&)>& adjust = {})
      : test_server(site.levels(), site.web(), adjust) {}

  std::uint16_t port() const { return server_->port(); }
  std::string editor_token() const { return server_->editor_token(); }
  std::string viewer_token() const { return server_->viewer_token(); }
  const std::string& admin_token() const { return server_->admin_token(); }
  server::server& get() { return *server_; }
  // Where sessions keep their state: a fresh folder of the test's own unless
  // `adjust` set one.
  const std::filesystem::path& state_dir() const { return state_path_; }

 private:
  temp_dir state_;
  std::filesystem::path state_path_;
  std::unique_ptr<server::server> server_;
};

}  // namespace roomcast::test
