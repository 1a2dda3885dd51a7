#pragma once

#include <cstdint>
#include <deque>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include <boost/beast/core/flat_buffer.hpp>
#include <boost/beast/http/message.hpp>
#include <boost/beast/http/string_body.hpp>
#include <boost/beast/websocket/stream.hpp>

#include "server/net/flex_stream.hpp"
#include "server/net/net_state.hpp"
#include "server/session/client_session.hpp"
#include "server/session/session_client.hpp"

namespace roomcast::server {

// One WebSocket connection: the handshake, the read loop and the writes. It
// sends queued text messages first (bounded; a newer presence replaces an
// unsent older one), then the client's newest frame. Lives while an operation
// holds shared_from_this(); everything runs on the connection's strand.
class websocket_session : public session_client,
                          public client_link,
                          public std::enable_shared_from_this<websocket_session> {
 public:
  websocket_session(flex_stream&& stream, net_state& state);
  ~websocket_session() override;

  void run(boost::beast::http::request<boost::beast::http::string_body> req);

  // session_client: called on the level session's strand.
  void deliver_text(std::shared_ptr<const std::string> text, bool replaceable) override;
  void deliver_scene(std::shared_ptr<const scene_snapshot> scene) override;
  void disconnect(end_code code) override;

  // client_link: called on this connection's strand.
  void send_text(std::shared_ptr<const std::string> text, bool replaceable = false) override;
  void frame_ready() override;
  void close(end_code code) override;
  std::shared_ptr<session_client> self() override { return shared_from_this(); }

 private:
  struct outgoing {
    std::shared_ptr<const std::string> text;
    bool replaceable = false;
  };
  // A client this far behind on text messages is disconnected.
  static constexpr std::size_t max_queued_texts = 256;

  void fail(boost::beast::error_code ec, const char* what);
  void on_accept(boost::beast::error_code ec);
  void do_read();
  void on_read(boost::beast::error_code ec, std::size_t bytes);
  void do_write();
  void on_write(boost::beast::error_code ec, std::size_t bytes);
  void on_close(boost::beast::error_code ec);
  void shut_down();

  boost::beast::websocket::stream<flex_stream> ws_;
  boost::beast::flat_buffer buffer_;
  net_state& state_;
  client_session client_;
  std::string peer_;

  bool accepted_ = false;                             // the handshake succeeded (counted in metrics::clients)
  bool open_ = false;                                 // accepted and nothing failed or closed yet
  bool writing_ = false;                              // a write or the close is in progress
  std::deque<outgoing> texts_;                        // not yet being written
  std::shared_ptr<const std::string> text_;           // the text being written
  std::shared_ptr<std::vector<std::uint8_t>> frame_;  // the frame being written
  std::optional<end_code> end_;                       // why it is closing, once it is
};

}  // namespace roomcast::server
