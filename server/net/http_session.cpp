#include "server/net/http_session.hpp"

#include <algorithm>
#include <chrono>

#include <spdlog/spdlog.h>
#include <boost/asio/dispatch.hpp>
#include <boost/asio/post.hpp>
#include <boost/beast/core/bind_handler.hpp>
#include <boost/beast/http/empty_body.hpp>
#include <boost/beast/http/read.hpp>
#include <boost/beast/http/write.hpp>
#include <boost/beast/websocket/rfc6455.hpp>

#include "server/net/boost_names.hpp"
#include "server/net/http_handler.hpp"
#include "server/net/origin.hpp"
#include "server/net/security_headers.hpp"
#include "server/net/websocket_session.hpp"

namespace roomcast::server {
namespace {

constexpr auto http_timeout = std::chrono::seconds(30);

}  // namespace

http_session::http_session(flex_stream&& stream, beast::flat_buffer&& buffer, net_state& state)
    : stream_(std::move(stream)), buffer_(std::move(buffer)), state_(state) {
  beast::error_code ec;
  const auto peer = beast::get_lowest_layer(stream_).socket().remote_endpoint(ec);
  if (!ec)
    from_trusted_proxy_ = std::find(state_.trusted_proxies.begin(), state_.trusted_proxies.end(),
                                    peer.address().to_string()) != state_.trusted_proxies.end();
}

void http_session::run() {
  // On the connection's strand, so nothing here races its handlers.
  asio::dispatch(stream_.get_executor(),
                 beast::bind_front_handler(&http_session::do_read, shared_from_this()));
}

void http_session::fail(beast::error_code ec, const char* what) {
  if (ec == asio::error::operation_aborted || ec == http::error::end_of_stream || ec == beast::error::timeout)
    return;
  spdlog::debug("http: {}: {}", what, ec.message());
}

void http_session::do_read() {
  parser_.emplace();
  parser_->header_limit(header_limit);
  // No limit while the header is read: the route decides it (on_read_header).
  parser_->body_limit(boost::none);
  api_request_ = false;
  beast::get_lowest_layer(stream_).expires_after(http_timeout);
  http::async_read_header(stream_, buffer_, *parser_,
                          beast::bind_front_handler(&http_session::on_read_header, shared_from_this()));
}

void http_session::on_read_header(beast::error_code ec, std::size_t bytes) {
  if (ec) return on_read(ec, bytes);
  const auto& req = parser_->get();
  api_request_ = is_api_target(req.target());
  origin_ = origin_of(req, stream_.encrypted(), from_trusted_proxy_);
  const std::uint64_t limit = body_limit_for(req, api(), body_limit);
  if (auto early = answer_before_body(req, api(), body_limit)) {
    // The body stays unread, so the connection cannot carry another request.
    return beast::async_write(stream_, std::move(*early),
                              beast::bind_front_handler(&http_session::on_write, shared_from_this(), false));
  }
  const auto length = parser_->content_length();
  if (length && *length > limit) return refuse(http::status::payload_too_large);
  parser_->body_limit(limit);
  if (req[http::field::expect] == "100-continue" && !parser_->is_done()) {
    // curl waits a second for this before it sends a large body.
    auto res = std::make_shared<http::response<http::empty_body>>(http::status::continue_, req.version());
    return http::async_write(stream_, *res,
                             [self = shared_from_this(), res](beast::error_code e, std::size_t) {
                               if (e) return self->fail(e, "write");
                               self->do_read_body();
                             });
  }
  do_read_body();
}

void http_session::do_read_body() {
  http::async_read(stream_, buffer_, *parser_,
                   beast::bind_front_handler(&http_session::on_read, shared_from_this()));
}

void http_session::on_read(beast::error_code ec, std::size_t) {
  if (ec == http::error::end_of_stream) return do_close();
  if (ec == http::error::header_limit) return refuse(http::status::request_header_fields_too_large);
  if (ec == http::error::body_limit) return refuse(http::status::payload_too_large);
  if (ec && ec.category() == beast::error_code(http::error::bad_target).category() &&
      ec != http::error::partial_message)
    return refuse(http::status::bad_request);
  if (ec) return fail(ec, "read");
  state_.shared.stats.http_requests.fetch_add(1);
  auto& req = parser_->get();
  if (websocket::is_upgrade(req)) {
    const std::string_view target = req.target();
    if (target.substr(0, target.find('?')) == "/ws") {
      if (!origin_allowed(req[http::field::origin], origin_.host, state_.allowed_origins)) {
        spdlog::info("ws: refused an upgrade from origin {}", std::string(req[http::field::origin]));
        return refuse(http::status::forbidden,
                      "this origin may not open a session here; the server's --allow-origin adds one");
      }
      std::make_shared<websocket_session>(std::move(stream_), state_)->run(parser_->release());
      return;
    }
  }
  // The target may carry a token in its query: log the path only.
  spdlog::debug("http: {} {}", std::string(req.method_string()),
                std::string(req.target().substr(0, req.target().find('?'))));
  const bool keep_alive = req.keep_alive();
  // Answers made off the I/O threads come back to this connection's strand.
  if (api_request_ && is_thumbnail_request(req))
    return answer_thumbnail(parser_->release(), api(),
                            [self = shared_from_this(), keep_alive](http::message_generator res) {
                              self->write_later(std::move(res), keep_alive);
                            });
  if (api_request_ && state_.off_io && waits_on_fleet(req)) {
    auto held = std::make_shared<http::request<http::string_body>>(parser_->release());
    return state_.off_io([self = shared_from_this(), held, keep_alive, api = api()] {
      self->write_later(
          handle_http_request(std::move(*held), self->state_.web_root, self->state_.shared.stats, api),
          keep_alive);
    });
  }
  beast::async_write(stream_,
                     handle_http_request(parser_->release(), state_.web_root, state_.shared.stats, api()),
                     beast::bind_front_handler(&http_session::on_write, shared_from_this(), keep_alive));
}

// From another thread: the answer is written on this connection's strand.
void http_session::write_later(http::message_generator res, bool keep_alive) {
  auto held = std::make_shared<http::message_generator>(std::move(res));
  asio::post(stream_.get_executor(), [self = shared_from_this(), keep_alive, held] {
    beast::async_write(self->stream_, std::move(*held),
                       beast::bind_front_handler(&http_session::on_write, self, keep_alive));
  });
}

void http_session::on_write(bool keep_alive, beast::error_code ec, std::size_t) {
  if (ec) return fail(ec, "write");
  if (!keep_alive) return do_close();
  do_read();
}

// Answers a request that could not be read, then closes: the rest of the
// stream cannot be trusted to start a new request.
void http_session::refuse(http::status status, std::string_view why) {
  if (api_request_ && status == http::status::payload_too_large) {
    const std::string limit = std::to_string(body_limit_for(parser_->get(), api(), body_limit));
    const std::string message =
        is_upload_request(parser_->get())
            ? "an upload is at most " + limit + " bytes (the server's --max-upload-bytes)"
            : "the body is over the limit of " + limit + " bytes";
    return beast::async_write(stream_, api_error(parser_->get(), api(), status, "too_large", message),
                              beast::bind_front_handler(&http_session::on_write, shared_from_this(), false));
  }
  auto res = std::make_shared<http::response<http::string_body>>(status, 11);
  res->set(http::field::server, "roomcast");
  add_security_headers(*res, origin_.scheme == "https", false);
  res->set(http::field::content_type, "text/plain; charset=utf-8");
  res->body() =
      std::string(http::obsolete_reason(status)) + (why.empty() ? "" : ": " + std::string(why)) + "\n";
  res->keep_alive(false);
  res->prepare_payload();
  http::async_write(stream_, *res, [self = shared_from_this(), res](beast::error_code ec, std::size_t) {
    if (ec) return self->fail(ec, "write");
    self->do_close();
  });
}

void http_session::do_close() {
  // A TLS peer that never answers close_notify must not hold the connection.
  beast::get_lowest_layer(stream_).expires_after(std::chrono::seconds(5));
  stream_.async_shutdown([self = shared_from_this()](beast::error_code) {});
}

}  // namespace roomcast::server
