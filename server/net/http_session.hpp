#pragma once

#include <memory>
#include <optional>

#include <boost/asio/ip/tcp.hpp>
#include <boost/beast/core/flat_buffer.hpp>
#include <boost/beast/http/parser.hpp>
#include <boost/beast/http/string_body.hpp>

#include "server/net/api_handler.hpp"
#include "server/net/flex_stream.hpp"
#include "server/net/forwarded.hpp"
#include "server/net/net_state.hpp"

namespace roomcast::server {

// One HTTP connection, plain or over TLS: reads requests (keep-alive) and
// answers them, or hands the stream to a websocket_session on an upgrade to
// /ws. Lives while an operation holds shared_from_this().
class http_session : public std::enable_shared_from_this<http_session> {
 public:
  static constexpr std::uint32_t header_limit = 8 * 1024;
  // For every route but uploads (api_handler.hpp), which allow more.
  static constexpr std::uint64_t body_limit = 1024 * 1024;

  // `buffer` holds what was read before (a TLS handshake's leftovers).
  http_session(flex_stream&& stream, boost::beast::flat_buffer&& buffer, net_state& state);
  void run();

 private:
  void fail(boost::beast::error_code ec, const char* what);
  void do_read();
  void on_read_header(boost::beast::error_code ec, std::size_t bytes);
  void do_read_body();
  void on_read(boost::beast::error_code ec, std::size_t bytes);
  void on_write(bool keep_alive, boost::beast::error_code ec, std::size_t bytes);
  void write_later(boost::beast::http::message_generator res, bool keep_alive);
  api_context api() const {
    return {state_.levels_root,
            &state_,
            state_.max_upload_bytes,
            state_.obj_limits,
            link_base(origin_, state_.public_url),
            origin_.scheme == "https"};
  }
  void refuse(boost::beast::http::status status, std::string_view why = {});
  void do_close();

  flex_stream stream_;
  boost::beast::flat_buffer buffer_;
  net_state& state_;
  std::optional<boost::beast::http::request_parser<boost::beast::http::string_body>> parser_;
  bool api_request_ = false;         // the request being read is for /api/: errors are JSON
  bool from_trusted_proxy_ = false;  // the peer is a --trusted-proxy
  request_origin origin_;            // of the request being read
};

}  // namespace roomcast::server
