#pragma once

// The WebSocket client of the load tools (roomcast-latency, roomcast-soak) and the
// group its clients of one run form. A client connects, says hello with the editor
// or the viewer token, asks for its view after the welcome, checks every frame
// against protocol v1 and acks it the moment it arrives (as a browser that draws
// instantly would), queues its writes, and closes politely. What it sends besides
// and what it makes of what arrives is its subclass's. All clients of a tool share
// one thread and never decode a frame, so that the server has the CPU.

#include <chrono>
#include <cstddef>
#include <cstdint>
#include <deque>
#include <functional>
#include <span>
#include <string>
#include <string_view>
#include <vector>

#include <boost/asio.hpp>
#include <boost/beast/core.hpp>
#include <boost/beast/websocket.hpp>
#include <boost/json.hpp>

#include "bench/support/bench_support.hpp"
#include "bench/support/frame_checks.hpp"
#include "bench/support/server_process.hpp"

namespace roomcast::bench {

// What a client asks: where the server is, what it calls itself, and its view.
struct client_config {
  endpoint where;
  std::string user_agent = "roomcast-bench";
  int width = 1280;
  int height = 720;
  std::string format = "jpeg";
  int quality = 75;
  int max_fps = 60;
  // The frame header version the hello asks for: 2 adds the camera a frame was
  // rendered from (docs/protocol.md "Frames").
  int frame_header = 1;
};

// Calls `then` once `after` has passed on `timer`, unless the wait is cancelled.
void call_after(boost::asio::steady_timer& timer, clock_type::duration after, std::function<void()> then);

// One WebSocket connection to the server, from connect to close, on the thread
// that runs `ioc`; whoever owns it outlives every operation of it.
class ws_client {
 public:
  // `viewer`: joins with the viewer token and expects the viewer role, else the
  // editor's. `name` is the one its hello gives.
  ws_client(boost::asio::io_context& ioc, const client_config& cfg, bool viewer, std::string name);
  ws_client(const ws_client&) = delete;
  ws_client& operator=(const ws_client&) = delete;
  virtual ~ws_client() = default;

  void start();
  // Stops the client's timer and closes the connection politely once queued
  // writes are out.
  void close();
  // Closes the socket at once.
  void force_close();

  // Joined and shown a first frame; a subclass may ask for more.
  virtual bool ready() const { return joined_ && frames_seen_ > 0; }
  // True once the connection is gone and no operation of this client is left.
  bool finished() const { return finished_; }
  const std::string& failure_text() const { return failure_; }
  // Protocol problems, server errors and the like, the first few.
  const std::vector<std::string>& notes() const { return notes_; }
  // Frames or messages that break protocol v1.
  std::uint64_t protocol_problems() const { return protocol_problems_; }
  std::uint64_t frames_seen() const { return frames_seen_; }

 protected:
  // After the view is asked for.
  virtual void on_welcome(const boost::json::object& welcome, clock_type::time_point now) = 0;
  // Any other message with a "type"; `text` is the message as it came.
  virtual void on_message(const std::string& type, const boost::json::object& message, std::string_view text,
                          clock_type::time_point now) = 0;
  // A frame that passed its checks, after its ack went out; `size` is the whole message's.
  virtual void on_frame(const server::frame_header& h, std::size_t size, clock_type::time_point now) = 0;
  // The same frame's image (after the header), before on_frame; only a client
  // that keeps pictures needs it.
  virtual void on_image(const server::frame_header&, std::span<const std::uint8_t>) {}

  void send(std::string message);
  void note(std::string text);
  // Something the server sent that breaks protocol v1.
  void problem(std::string text);
  // The client's failure, unless it has one already.
  void fail(std::string text);
  // Calls `then` at `at` unless stop_timer() or another arm_timer() comes first.
  void arm_timer(clock_type::time_point at, std::function<void()> then);
  void stop_timer();

  bool open() const { return open_; }
  bool joined() const { return joined_; }
  bool closing() const { return closing_; }

  // Of the last input message sent: a frame may not say a later one was applied.
  std::uint32_t seq_ = 0;

 private:
  void fail(boost::beast::error_code ec, const char* what);
  void on_dead();
  void on_resolve(boost::beast::error_code ec, const boost::asio::ip::tcp::resolver::results_type& results);
  void on_connect(boost::beast::error_code ec, const boost::asio::ip::tcp::endpoint& ep);
  void on_handshake(boost::beast::error_code ec);
  void do_read();
  void on_read(boost::beast::error_code ec);
  void on_text(std::string_view text, clock_type::time_point now);
  void on_binary(std::span<const std::uint8_t> message, clock_type::time_point now);
  void do_write();
  void on_write(boost::beast::error_code ec);
  void do_close();
  std::string close_reason() const;

  const client_config& cfg_;
  const bool viewer_;
  const std::string name_;
  boost::asio::ip::tcp::resolver resolver_;
  boost::beast::websocket::stream<boost::beast::tcp_stream> ws_;
  boost::asio::steady_timer timer_;
  std::uint64_t timer_generation_ = 0;
  boost::beast::flat_buffer buffer_;
  std::deque<std::string> queue_;
  std::string host_header_;
  std::string failure_;
  std::vector<std::string> notes_;
  std::uint64_t protocol_problems_ = 0;
  frame_checker checker_;
  std::uint64_t frames_seen_ = 0;
  bool open_ = false;
  bool joined_ = false;
  bool writing_ = false;
  bool closing_ = false;
  bool close_started_ = false;
  bool finished_ = false;
};

// The clients of one run: they start together, the run begins when all are
// ready, and they close together.
class client_group {
 public:
  explicit client_group(boost::asio::io_context& ioc) : timer_(ioc) {}

  void add(ws_client& client) { clients_.push_back(&client); }
  void start();
  // Polls until every client is ready, then calls `ready`. When a client fails
  // first or `limit` passes, calls `failed` with why and closes them all.
  void when_ready(std::chrono::seconds limit, std::function<void()> ready,
                  std::function<void(std::string)> failed);
  // Closes every client, then waits for them to finish; a server that never
  // answers the close must not hang the tool, so after 3 s the sockets are just
  // closed.
  void close_all();

 private:
  void poll_ready(clock_type::time_point deadline, std::chrono::seconds limit, std::function<void()> ready,
                  std::function<void(std::string)> failed);
  void poll_closed(clock_type::time_point deadline);

  std::vector<ws_client*> clients_;
  boost::asio::steady_timer timer_;
};

}  // namespace roomcast::bench
