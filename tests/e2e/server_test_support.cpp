#include "tests/e2e/server_test_support.hpp"

#include <cctype>
#include <stdexcept>

#include <spdlog/spdlog.h>
#include <boost/asio/connect.hpp>
#include <boost/asio/ip/tcp.hpp>
#include <boost/asio/post.hpp>
#include <boost/asio/ssl/host_name_verification.hpp>
#include <boost/beast/core/bind_handler.hpp>
#include <boost/beast/core/buffers_to_string.hpp>
#include <boost/beast/http.hpp>
#include <boost/json.hpp>

#include "codecs/image_encoders.hpp"
#include "renderer/image_io.hpp"

namespace roomcast::test {

namespace asio = boost::asio;
namespace beast = boost::beast;
namespace http = beast::http;
namespace websocket = beast::websocket;
namespace json = boost::json;
using tcp = asio::ip::tcp;

server::flex_stream connect_stream(asio::io_context& ioc, std::uint16_t port,
                                   const std::optional<tls_client>& tls) {
  beast::tcp_stream tcp(ioc);
  tcp.connect(tcp::endpoint(asio::ip::make_address("127.0.0.1"), port));
  if (!tls) return server::flex_stream(std::move(tcp));
  auto ctx = std::make_shared<asio::ssl::context>(asio::ssl::context::tls_client);
  ctx->load_verify_file(tls->ca_file.string());
  ctx->set_verify_mode(asio::ssl::verify_peer);
  server::flex_stream::tls_stream stream(std::move(tcp), *ctx);
  if (!SSL_set_tlsext_host_name(stream.native_handle(), tls->host.c_str()))
    throw std::runtime_error("cannot set the TLS server name");
  stream.set_verify_callback(asio::ssl::host_name_verification(tls->host));
  stream.handshake(asio::ssl::stream_base::client);
  return server::flex_stream(std::move(stream), ctx);
}

ws_client::ws_client(std::uint16_t port, const std::optional<tls_client>& tls, const std::string& target)
    : work_(ioc_.get_executor()), ws_(connect_stream(ioc_, port, tls)) {
  ws_.handshake((tls ? tls->host : std::string("127.0.0.1")) + ":" + std::to_string(port), target);
  ws_.read_message_max(64 << 20);
  do_read();
  thread_ = std::thread([this] { ioc_.run(); });
}

ws_client::~ws_client() {
  asio::post(ioc_, [this] {
    beast::error_code ec;
    beast::get_lowest_layer(ws_).socket().close(ec);
  });
  work_.reset();
  thread_.join();
}

void ws_client::do_read() {
  ws_.async_read(buffer_, [this](beast::error_code ec, std::size_t) {
    std::lock_guard lock(mutex_);
    if (ec) {
      closed_ = true;
      close_code_ = ws_.reason().code;
      close_reason_ = std::string(ws_.reason().reason.data(), ws_.reason().reason.size());
      cv_.notify_all();
      return;
    }
    received_.push_back({!ws_.got_text(), beast::buffers_to_string(buffer_.data())});
    buffer_.consume(buffer_.size());
    cv_.notify_all();
    do_read();
  });
}

void ws_client::send(std::string text) {
  asio::post(ioc_, [this, text = std::move(text)]() mutable {
    writes_.emplace_back(false, std::move(text));
    if (!writing_) do_write();
  });
}

void ws_client::send_binary(std::string bytes) {
  asio::post(ioc_, [this, bytes = std::move(bytes)]() mutable {
    writes_.emplace_back(true, std::move(bytes));
    if (!writing_) do_write();
  });
}

void ws_client::do_write() {
  if (writes_.empty()) return;
  writing_ = true;
  ws_.binary(writes_.front().first);
  ws_.async_write(asio::buffer(writes_.front().second), [this](beast::error_code ec, std::size_t) {
    writing_ = false;
    writes_.pop_front();
    if (ec) writes_.clear();
    do_write();
  });
}

std::optional<ws_client::message> ws_client::next(std::chrono::milliseconds timeout) {
  std::unique_lock lock(mutex_);
  if (!cv_.wait_for(lock, timeout, [&] { return !received_.empty() || closed_; })) return std::nullopt;
  if (received_.empty()) return std::nullopt;
  message m = std::move(received_.front());
  received_.pop_front();
  return m;
}

std::optional<json::object> ws_client::next_of_type(std::string_view type,
                                                    std::chrono::milliseconds timeout) {
  const auto deadline = std::chrono::steady_clock::now() + timeout;
  for (;;) {
    const auto left =
        std::chrono::duration_cast<std::chrono::milliseconds>(deadline - std::chrono::steady_clock::now());
    if (left.count() <= 0) return std::nullopt;
    auto m = next(left);
    if (!m) return std::nullopt;
    if (m->binary) continue;
    boost::system::error_code ec;
    json::value v = json::parse(m->data, ec);
    if (ec || !v.is_object()) continue;
    const json::value* t = v.as_object().if_contains("type");
    if (t && t->is_string() && t->as_string() == type) return v.as_object();
  }
}

std::optional<ws_client::frame> ws_client::next_frame(std::chrono::milliseconds timeout) {
  const auto deadline = std::chrono::steady_clock::now() + timeout;
  for (;;) {
    const auto left =
        std::chrono::duration_cast<std::chrono::milliseconds>(deadline - std::chrono::steady_clock::now());
    if (left.count() <= 0) return std::nullopt;
    auto m = next(left);
    if (!m) return std::nullopt;
    if (!m->binary) continue;
    const auto* bytes = reinterpret_cast<const std::uint8_t*>(m->data.data());
    auto h = server::read_frame_header({bytes, m->data.size()});
    if (!h) throw std::runtime_error("a binary message without a valid frame header");
    return frame{*h, m->data.substr(server::header_bytes(*h))};
  }
}

std::optional<std::uint16_t> ws_client::wait_closed(std::chrono::milliseconds timeout) {
  std::unique_lock lock(mutex_);
  if (!cv_.wait_for(lock, timeout, [&] { return closed_; })) return std::nullopt;
  return close_code_;
}

std::string ws_client::close_reason() {
  std::lock_guard lock(mutex_);
  return close_reason_;
}

void ws_client::close() {
  asio::post(ioc_, [this] { ws_.async_close(websocket::close_code::normal, [](beast::error_code) {}); });
  wait_closed();
}

std::optional<json::object> ws_client::join(const std::string& token, int width, int height,
                                            const std::string& session,
                                            const std::vector<std::string>& formats) {
  json::object hello{{"type", "hello"}, {"protocol", 1},  {"session", session}, {"token", token},
                     {"name", "test"},  {"width", width}, {"height", height}};
  if (!formats.empty()) {
    json::array list;
    for (const std::string& f : formats) list.emplace_back(f);
    hello["formats"] = std::move(list);
  }
  send(json::serialize(hello));
  return next_of_type("welcome");
}

void ws_client::ack(std::uint32_t frame) {
  send(json::serialize(json::object{{"type", "ack"}, {"frame", frame}}));
}

namespace {

http_reply reply_of(const http::response<http::string_body>& res) {
  http_reply out;
  out.status = int(res.result_int());
  out.content_type = std::string(res[http::field::content_type]);
  out.content_length = std::string(res[http::field::content_length]);
  out.body = res.body();
  for (const auto& f : res) {
    std::string name(f.name_string());
    for (char& c : name) c = char(std::tolower(static_cast<unsigned char>(c)));
    out.fields[name] = std::string(f.value());
  }
  return out;
}

}  // namespace

http_reply http_request(std::uint16_t port, const std::string& target, const std::string& method,
                        const std::string& extra_header) {
  asio::io_context ioc;
  tcp::socket socket(ioc);
  socket.connect(tcp::endpoint(asio::ip::make_address("127.0.0.1"), port));
  http::request<http::empty_body> req{http::string_to_verb(method), target, 11};
  if (req.method() == http::verb::unknown) req.method_string(method);
  req.set(http::field::host, "127.0.0.1");
  req.keep_alive(false);
  if (!extra_header.empty()) req.set("X-Extra", extra_header);
  http::write(socket, req);
  beast::flat_buffer buffer;
  http::response_parser<http::string_body> parser;
  parser.skip(method == "HEAD");
  http::read(socket, buffer, parser);
  return reply_of(parser.get());
}

http_reply http_call(std::uint16_t port, const std::string& method, const std::string& target,
                     const std::string& body, const std::string& bearer) {
  asio::io_context ioc;
  tcp::socket socket(ioc);
  socket.connect(tcp::endpoint(asio::ip::make_address("127.0.0.1"), port));
  http::request<http::string_body> req{http::string_to_verb(method), target, 11};
  req.set(http::field::host, "127.0.0.1");
  if (!bearer.empty()) req.set(http::field::authorization, "Bearer " + bearer);
  req.keep_alive(false);
  req.body() = body;
  req.prepare_payload();
  http::write(socket, req);
  beast::flat_buffer buffer;
  http::response<http::string_body> res;
  http::read(socket, buffer, res);
  return reply_of(res);
}

namespace {

constexpr const char* cube_obj =
    "v -0.5 0 -0.5\nv 0.5 0 -0.5\nv 0.5 1 -0.5\nv -0.5 1 -0.5\n"
    "v -0.5 0 0.5\nv 0.5 0 0.5\nv 0.5 1 0.5\nv -0.5 1 0.5\n"
    "f 1 4 3 2\nf 5 6 7 8\nf 1 5 8 4\nf 2 3 7 6\nf 4 8 7 3\nf 1 2 6 5\n";

}  // namespace

tiny_site::tiny_site(bool moving_sprite) {
  dir.write("levels/cube.obj", cube_obj);
  std::string sprites = "[]";
  if (moving_sprite) {
    render::image img(4, 4);
    for (auto& b : img.rgba) b = 255;
    auto png = render::encode_png(img);
    if (!png || !render::write_file(levels() / "dot.png", *png))
      throw std::runtime_error("cannot write dot.png");
    sprites = R"([{"id":"s1","texture":"dot.png","position":[-1.5,0,0],"size":[0.5,0.5],
                   "target":[1.5,0,0],"speed":2,"loop":true}])";
  }
  dir.write("levels/default.json", R"({"format":"roomcast-level","version":1,"name":"tiny",
    "models":[{"id":"m1","asset":"cube.obj","position":[0,0,0],"pivot":"origin"}],
    "lights":[{"id":"l1","position":[1,3,3],"power":6}],
    "sprites":)" + sprites + R"(,
    "ambient":0.3,
    "spawn":{"position":[0,0.5,3],"yaw":0,"pitch":0}})");
  dir.write("web/index.html", "<!doctype html><title>roomcast</title>\n");
  dir.write("web/app.js", "export {};\n");
}

test_server::test_server(const std::filesystem::path& levels, const std::filesystem::path& web,
                         const std::function<void(server::server_options&)>& adjust) {
  spdlog::set_level(spdlog::level::warn);
  server::server_options o;
  o.port = 0;
  o.levels_dir = levels;
  o.web_dir = web;
  o.render_threads = 2;
  o.io_threads = 2;
  o.default_view.width = 64;
  o.default_view.height = 48;
  o.state_dir = state_.path() / "state";
  // Frames keep the view's size on a test machine slowed by the sanitizers
  // (the stream tests show the half size under load, render_load).
  o.half_size_under_load = false;
  if (adjust) adjust(o);
  state_path_ = o.state_dir;
  server_ = std::make_unique<server::server>(o);
  auto started = server_->start();
  if (!started) throw std::runtime_error("server did not start: " + started.message());
}

}  // namespace roomcast::test
