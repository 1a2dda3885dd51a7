#pragma once

#include <memory>
#include <optional>

#include <boost/asio/ip/tcp.hpp>
#include <boost/beast/core/flat_buffer.hpp>
#include <boost/beast/core/tcp_stream.hpp>
#include <boost/beast/http/empty_body.hpp>
#include <boost/beast/http/parser.hpp>

#include "server/net/flex_stream.hpp"
#include "server/net/net_state.hpp"
#include "server/net/tls_context.hpp"

namespace roomcast::server {

// A new connection to a TLS port, until it is known what it speaks: a TLS
// ClientHello gets the handshake and then an http_session over TLS; plain
// HTTP gets a redirect to https:// (GET and HEAD) or a 400 that says the
// port speaks HTTPS, and is closed; either way nothing waits past a
// timeout. Lives while an operation holds shared_from_this().
class tls_session : public std::enable_shared_from_this<tls_session> {
 public:
  tls_session(boost::asio::ip::tcp::socket&& socket, std::shared_ptr<tls_files> tls, net_state& state);
  void run();

 private:
  void on_detect(boost::beast::error_code ec, bool tls);
  void on_handshake(boost::beast::error_code ec, std::size_t used);
  void on_plain_header(boost::beast::error_code ec, std::size_t);

  boost::beast::tcp_stream stream_;
  boost::beast::flat_buffer buffer_;
  std::shared_ptr<tls_files> tls_;
  net_state& state_;
  std::optional<flex_stream> encrypted_;  // during the handshake
  std::optional<boost::beast::http::request_parser<boost::beast::http::empty_body>> plain_;
};

}  // namespace roomcast::server
