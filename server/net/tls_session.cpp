#include "server/net/tls_session.hpp"

#include <chrono>
#include <string>

#include <spdlog/spdlog.h>
#include <boost/asio/dispatch.hpp>
#include <boost/beast/core/bind_handler.hpp>
#include <boost/beast/core/detect_ssl.hpp>
#include <boost/beast/http/read.hpp>
#include <boost/beast/http/string_body.hpp>
#include <boost/beast/http/write.hpp>
#include <boost/beast/websocket/rfc6455.hpp>

#include "server/net/boost_names.hpp"
#include "server/net/forwarded.hpp"
#include "server/net/http_session.hpp"
#include "server/net/security_headers.hpp"

namespace roomcast::server {
namespace {

// A client gets this long to say whether it speaks TLS and to finish the handshake.
constexpr auto handshake_timeout = std::chrono::seconds(10);

// The answer to plain HTTP on a TLS port. A browser is sent to the same
// address over https:// (307: temporary, so a browser does not remember it
// for a port that may serve plain HTTP another day); anything else, a
// WebSocket upgrade included, is told what the port speaks.
http::response<http::string_body> plain_http_answer(const http::request_header<>& req, bool parsed) {
  const std::string host = parsed ? std::string(req[http::field::host]) : std::string();
  const bool redirect = parsed && is_valid_host(host) && !websocket::is_upgrade(req) &&
                        (req.method() == http::verb::get || req.method() == http::verb::head);
  http::response<http::string_body> res{
      redirect ? http::status::temporary_redirect : http::status::bad_request, 11};
  res.set(http::field::server, "roomcast");
  add_security_headers(res, false, false);
  res.set(http::field::content_type, "text/plain; charset=utf-8");
  res.set(http::field::cache_control, "no-store");
  const std::string https = "https://" + (host.empty() || !is_valid_host(host) ? "<host>:<port>" : host);
  if (redirect) res.set(http::field::location, https + std::string(req.target()));
  res.body() = "this port speaks HTTPS only (TLS): use " + https + "/ (and wss:// for WebSocket)\n";
  res.keep_alive(false);
  res.prepare_payload();
  return res;
}

}  // namespace

tls_session::tls_session(asio::ip::tcp::socket&& socket, std::shared_ptr<tls_files> tls, net_state& state)
    : stream_(std::move(socket)), tls_(std::move(tls)), state_(state) {}

void tls_session::run() {
  asio::dispatch(stream_.get_executor(), [self = shared_from_this()] {
    self->stream_.expires_after(handshake_timeout);
    beast::async_detect_ssl(self->stream_, self->buffer_,
                            beast::bind_front_handler(&tls_session::on_detect, self));
  });
}

void tls_session::on_detect(beast::error_code ec, bool tls) {
  if (ec) return;  // closed or timed out before a byte that tells
  if (!tls) {
    // The bytes read so far stay in buffer_: the parser starts from them.
    plain_.emplace();
    plain_->header_limit(http_session::header_limit);
    return http::async_read_header(
        stream_, buffer_, *plain_,
        beast::bind_front_handler(&tls_session::on_plain_header, shared_from_this()));
  }
  auto context = tls_->current();
  encrypted_.emplace(flex_stream::tls_stream(std::move(stream_), *context), context);
  encrypted_->tls()->async_handshake(
      asio::ssl::stream_base::server, buffer_.data(),
      beast::bind_front_handler(&tls_session::on_handshake, shared_from_this()));
}

void tls_session::on_handshake(beast::error_code ec, std::size_t used) {
  if (ec) {
    // A browser that does not trust the certificate ends here, and says so itself.
    spdlog::debug("tls: handshake: {}", ec.message());
    return;
  }
  buffer_.consume(used);
  std::make_shared<http_session>(std::move(*encrypted_), std::move(buffer_), state_)->run();
}

void tls_session::on_plain_header(beast::error_code ec, std::size_t) {
  if (ec == beast::error::timeout || ec == asio::error::operation_aborted || ec == http::error::end_of_stream)
    return;
  spdlog::debug("tls: plain HTTP on the TLS port");
  auto res = std::make_shared<http::response<http::string_body>>(plain_http_answer(plain_->get(), !ec));
  http::async_write(stream_, *res, [self = shared_from_this(), res](beast::error_code, std::size_t) {
    beast::error_code ignored;
    self->stream_.socket().shutdown(asio::ip::tcp::socket::shutdown_send, ignored);
  });
}

}  // namespace roomcast::server
