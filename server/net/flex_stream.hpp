#pragma once

#include <memory>
#include <utility>
#include <variant>

#include <boost/asio/ssl/context.hpp>
#include <boost/beast/core/role.hpp>
#include <boost/beast/core/tcp_stream.hpp>
#include <boost/beast/ssl/ssl_stream.hpp>
#include <boost/beast/websocket/ssl.hpp>
#include <boost/beast/websocket/teardown.hpp>

namespace roomcast::server {

// A connection's byte stream: plain TCP, or TLS over TCP. The HTTP and
// WebSocket sessions are written once, over this type; each operation goes
// to the one stream the connection has. Beast's get_lowest_layer reaches
// the TCP stream (its timeouts, its socket) through next_layer().
class flex_stream {
 public:
  using plain_stream = boost::beast::tcp_stream;
  using tls_stream = boost::beast::ssl_stream<boost::beast::tcp_stream>;
  using executor_type = plain_stream::executor_type;

  explicit flex_stream(plain_stream&& s) : stream_(std::in_place_type<plain_stream>, std::move(s)) {}
  // The context stays alive while the connection does, whatever a reload
  // of the certificate does meanwhile.
  flex_stream(tls_stream&& s, std::shared_ptr<boost::asio::ssl::context> context)
      : stream_(std::in_place_type<tls_stream>, std::move(s)), context_(std::move(context)) {}

  bool encrypted() const { return std::holds_alternative<tls_stream>(stream_); }
  tls_stream* tls() noexcept { return std::get_if<tls_stream>(&stream_); }
  executor_type get_executor() noexcept { return next_layer().get_executor(); }
  plain_stream& next_layer() noexcept {
    if (auto* tls = std::get_if<tls_stream>(&stream_)) return tls->next_layer();
    return std::get<plain_stream>(stream_);
  }
  const plain_stream& next_layer() const noexcept {
    if (const auto* tls = std::get_if<tls_stream>(&stream_)) return tls->next_layer();
    return std::get<plain_stream>(stream_);
  }

  template <class MutableBuffers, class Handler>
  void async_read_some(const MutableBuffers& buffers, Handler&& handler) {
    std::visit([&](auto& s) { s.async_read_some(buffers, std::forward<Handler>(handler)); }, stream_);
  }
  template <class ConstBuffers, class Handler>
  void async_write_some(const ConstBuffers& buffers, Handler&& handler) {
    std::visit([&](auto& s) { s.async_write_some(buffers, std::forward<Handler>(handler)); }, stream_);
  }

  // Blocking forms, for clients (tests, benchmarks); the server never blocks.
  template <class MutableBuffers>
  std::size_t read_some(const MutableBuffers& buffers, boost::beast::error_code& ec) {
    return std::visit([&](auto& s) { return s.read_some(buffers, ec); }, stream_);
  }
  template <class MutableBuffers>
  std::size_t read_some(const MutableBuffers& buffers) {
    return std::visit([&](auto& s) { return s.read_some(buffers); }, stream_);
  }
  template <class ConstBuffers>
  std::size_t write_some(const ConstBuffers& buffers, boost::beast::error_code& ec) {
    return std::visit([&](auto& s) { return s.write_some(buffers, ec); }, stream_);
  }
  template <class ConstBuffers>
  std::size_t write_some(const ConstBuffers& buffers) {
    return std::visit([&](auto& s) { return s.write_some(buffers); }, stream_);
  }

  // Ends an HTTP connection: TLS's close_notify first when encrypted (bounded
  // by the TCP stream's timeout), then the TCP send side. handler(error_code).
  template <class Handler>
  void async_shutdown(Handler&& handler) {
    if (auto* tls = std::get_if<tls_stream>(&stream_))
      return tls->async_shutdown(
          [this, h = std::forward<Handler>(handler)](boost::beast::error_code) mutable {
            shutdown_tcp();
            h(boost::beast::error_code{});
          });
    shutdown_tcp();
    handler(boost::beast::error_code{});
  }

  // The WebSocket close handshake's last step (Beast finds these by ADL).
  friend void teardown(boost::beast::role_type role, flex_stream& s, boost::beast::error_code& ec) {
    using boost::beast::websocket::teardown;
    std::visit([&](auto& stream) { teardown(role, stream, ec); }, s.stream_);
  }
  template <class Handler>
  friend void async_teardown(boost::beast::role_type role, flex_stream& s, Handler&& handler) {
    using boost::beast::websocket::async_teardown;
    std::visit([&](auto& stream) { async_teardown(role, stream, std::forward<Handler>(handler)); },
               s.stream_);
  }

 private:
  void shutdown_tcp() {
    boost::beast::error_code ignored;
    next_layer().socket().shutdown(boost::asio::ip::tcp::socket::shutdown_send, ignored);
  }

  std::variant<plain_stream, tls_stream> stream_;
  std::shared_ptr<boost::asio::ssl::context> context_;
};

}  // namespace roomcast::server
