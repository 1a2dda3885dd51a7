#include "server/net/websocket_session.hpp"

#include <algorithm>

#include <spdlog/spdlog.h>
#include <boost/asio/post.hpp>
#include <boost/beast/core/bind_handler.hpp>
#include <boost/beast/version.hpp>
#include <boost/beast/websocket/error.hpp>

#include "server/net/boost_names.hpp"
#include "server/session/messages.hpp"

namespace roomcast::server {
namespace {

// Client messages are at most the server's max_message_bytes (docs/protocol.md:
// 64 KiB by default). The limit is checked here, not with read_message_max: on that
// error Beast 1.81 sends its close frame and then closes the socket after
// reading one 2 KiB chunk (its teardown never counts what it read), so a
// client still sending gets a reset and often never sees the 1009. Our own
// close handshake drains the rest of the message first. Beast's limit stays
// as a backstop for giants.
constexpr std::size_t read_chunk_bytes = 16 * 1024;
constexpr std::size_t beast_message_max = 16 * 1024 * 1024;

// The WebSocket close code for each way the server ends a connection; the
// reason sent with it is the end code's name.
websocket::close_reason close_reason_for(end_code code) {
  const auto close = [&] {
    switch (code) {
      case end_code::unauthorized:
      case end_code::link_regenerated:
      case end_code::removed:
      case end_code::replaced:
        return websocket::close_code::policy_error;
      case end_code::full:
        return websocket::close_code::try_again_later;
      case end_code::too_large:
        return websocket::close_code::too_big;
      case end_code::stopping:
        return websocket::close_code::going_away;
    }
    return websocket::close_code::internal_error;
  }();
  return websocket::close_reason(close, to_string(code));
}

std::string peer_of(const asio::ip::tcp::socket& s) {
  beast::error_code ec;
  const auto ep = s.remote_endpoint(ec);
  return ec ? std::string("?") : ep.address().to_string() + ":" + std::to_string(ep.port());
}

}  // namespace

websocket_session::websocket_session(flex_stream&& stream, net_state& state)
    : ws_(std::move(stream)),
      state_(state),
      client_(ws_.get_executor(), *this, state.shared),
      peer_(peer_of(beast::get_lowest_layer(ws_).socket())) {}

websocket_session::~websocket_session() {
  if (accepted_) state_.shared.stats.clients.fetch_sub(1);
}

void websocket_session::fail(beast::error_code ec, const char* what) {
  if (ec == asio::error::operation_aborted || ec == websocket::error::closed) return;
  spdlog::info("ws {}: {}: {}", peer_, what, ec.message());
}

void websocket_session::run(http::request<http::string_body> req) {
  // The WebSocket stream keeps its own timeouts (handshake, idle with pings).
  beast::get_lowest_layer(ws_).expires_never();
  ws_.set_option(websocket::stream_base::timeout::suggested(beast::role_type::server));
  ws_.set_option(websocket::stream_base::decorator(
      [](websocket::response_type& res) { res.set(http::field::server, "roomcast"); }));
  websocket::permessage_deflate deflate;  // frames are JPEG or PNG already
  deflate.server_enable = false;
  deflate.client_enable = false;
  ws_.set_option(deflate);
  ws_.read_message_max(std::max(beast_message_max, 4 * state_.max_message_bytes));
  ws_.async_accept(req, beast::bind_front_handler(&websocket_session::on_accept, shared_from_this()));
}

void websocket_session::on_accept(beast::error_code ec) {
  if (ec) return fail(ec, "accept");
  accepted_ = open_ = true;
  state_.shared.stats.clients.fetch_add(1);
  spdlog::info("ws {}: connected", peer_);
  do_read();
  do_write();
}

void websocket_session::do_read() {
  ws_.async_read_some(buffer_, read_chunk_bytes,
                      beast::bind_front_handler(&websocket_session::on_read, shared_from_this()));
}

void websocket_session::on_read(beast::error_code ec, std::size_t) {
  if (ec) {
    fail(ec, "read");
    return shut_down();
  }
  if (buffer_.size() > state_.max_message_bytes) {
    // Read no further: the close handshake reads and drops the rest.
    spdlog::info("ws {}: a message over {} bytes, closing", peer_, state_.max_message_bytes);
    buffer_.clear();
    state_.shared.stats.ws_messages_received.fetch_add(1);
    send_text(std::make_shared<const std::string>(
        error_message(error_kind::too_large,
                      "a message over " + std::to_string(state_.max_message_bytes) +
                          " bytes (the server's --max-message-bytes)",
                      std::nullopt)));
    return close(end_code::too_large);
  }
  if (!ws_.is_message_done()) return do_read();
  state_.shared.stats.ws_messages_received.fetch_add(1);
  if (!ws_.got_text()) {
    send_text(std::make_shared<const std::string>(
        error_message(error_kind::bad_json, "expected a text message holding JSON", std::nullopt)));
  } else {
    const auto data = buffer_.cdata();
    client_.on_text(std::string_view(static_cast<const char*>(data.data()), data.size()));
  }
  buffer_.consume(buffer_.size());
  if (open_) do_read();
}

void websocket_session::deliver_text(std::shared_ptr<const std::string> text, bool replaceable) {
  asio::post(ws_.get_executor(), [self = shared_from_this(), text = std::move(text), replaceable]() mutable {
    self->send_text(std::move(text), replaceable);
  });
}

void websocket_session::deliver_scene(std::shared_ptr<const scene_snapshot> scene) {
  asio::post(ws_.get_executor(), [self = shared_from_this(), scene = std::move(scene)]() mutable {
    self->client_.on_scene(std::move(scene));
  });
}

void websocket_session::disconnect(end_code code) {
  asio::post(ws_.get_executor(), [self = shared_from_this(), code] { self->close(code); });
}

void websocket_session::send_text(std::shared_ptr<const std::string> text, bool replaceable) {
  if (!open_ || end_) return;
  if (replaceable)
    for (outgoing& o : texts_)
      if (o.replaceable) {
        o.text = std::move(text);  // the newer state supersedes the unsent one
        return;
      }
  if (texts_.size() >= max_queued_texts) {
    // The client does not read: let it go rather than let the queue grow.
    spdlog::warn("ws {}: too far behind, disconnecting", peer_);
    beast::error_code ec;
    beast::get_lowest_layer(ws_).socket().close(ec);
    return shut_down();
  }
  texts_.push_back({std::move(text), replaceable});
  do_write();
}

void websocket_session::frame_ready() {
  do_write();
}

void websocket_session::close(end_code code) {
  if (!open_ || end_) return;
  end_ = code;
  do_write();
}

// Text first (welcome before any frame; replies and presence are small), then
// the close if one was asked for, then the newest frame if the client may have one.
void websocket_session::do_write() {
  if (writing_ || !open_) return;
  if (!texts_.empty()) {
    text_ = std::move(texts_.front().text);
    texts_.pop_front();
    writing_ = true;
    ws_.text(true);
    ws_.async_write(asio::buffer(*text_),
                    beast::bind_front_handler(&websocket_session::on_write, shared_from_this()));
    return;
  }
  if (end_) {
    writing_ = true;
    ws_.async_close(close_reason_for(*end_),
                    beast::bind_front_handler(&websocket_session::on_close, shared_from_this()));
    return;
  }
  if (auto frame = client_.take_frame()) {
    frame_ = std::move(frame);
    writing_ = true;
    ws_.binary(true);
    ws_.async_write(asio::buffer(*frame_),
                    beast::bind_front_handler(&websocket_session::on_write, shared_from_this()));
  }
}

void websocket_session::on_write(beast::error_code ec, std::size_t bytes) {
  writing_ = false;
  if (ec) {
    fail(ec, "write");
    return shut_down();
  }
  state_.shared.stats.bytes_sent.fetch_add(bytes);
  text_.reset();
  if (frame_) {
    frame_.reset();
    state_.shared.stats.frames_sent.fetch_add(1);
    client_.frame_written();  // may offer the next frame: do_write below sends it
  }
  do_write();
}

void websocket_session::on_close(beast::error_code ec) {
  writing_ = false;
  if (ec) fail(ec, "close");
  shut_down();
}

void websocket_session::shut_down() {
  if (!open_) return;
  open_ = false;
  texts_.clear();
  client_.on_closed();
  spdlog::info("ws {}: disconnected", peer_);
}

}  // namespace roomcast::server
