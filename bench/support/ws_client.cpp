#include "bench/support/ws_client.hpp"

#include <algorithm>
#include <utility>

namespace roomcast::bench {

namespace beast = boost::beast;
namespace websocket = beast::websocket;
namespace net = boost::asio;
namespace json = boost::json;
using tcp = net::ip::tcp;
using namespace std::chrono_literals;

void call_after(net::steady_timer& timer, clock_type::duration after, std::function<void()> then) {
  timer.expires_after(after);
  timer.async_wait([then = std::move(then)](beast::error_code ec) {
    if (!ec) then();
  });
}

ws_client::ws_client(net::io_context& ioc, const client_config& cfg, bool viewer, std::string name)
    : cfg_(cfg), viewer_(viewer), name_(std::move(name)), resolver_(ioc), ws_(ioc), timer_(ioc) {}

void ws_client::start() {
  resolver_.async_resolve(
      cfg_.where.host, cfg_.where.port,
      [this](beast::error_code ec, const tcp::resolver::results_type& r) { on_resolve(ec, r); });
}

void ws_client::close() {
  closing_ = true;
  stop_timer();
  if (!open_) return force_close();
  if (!writing_) do_close();
}

void ws_client::force_close() {
  closing_ = true;
  timer_.cancel();
  resolver_.cancel();
  beast::get_lowest_layer(ws_).close();
}

void ws_client::note(std::string text) {
  if (notes_.size() < 8) notes_.push_back(std::move(text));
}

void ws_client::problem(std::string text) {
  ++protocol_problems_;
  note(std::move(text));
}

void ws_client::fail(std::string text) {
  if (failure_.empty()) failure_ = std::move(text);
}

void ws_client::arm_timer(clock_type::time_point at, std::function<void()> then) {
  // A timer that already fired cannot be cancelled; the generation tells its
  // handler that it is stale.
  const std::uint64_t generation = ++timer_generation_;
  timer_.expires_at(at);
  timer_.async_wait([this, generation, then = std::move(then)](beast::error_code ec) {
    if (!ec && generation == timer_generation_) then();
  });
}

void ws_client::stop_timer() {
  ++timer_generation_;
  timer_.cancel();
}

void ws_client::fail(beast::error_code ec, const char* what) {
  if (ec == net::error::operation_aborted || ec == websocket::error::closed) return;
  if (closing_) return;  // Whatever happens while closing is not the server's fault.
  fail(std::string(what) + ": " + ec.message());
}

// The read loop (or the connect before it) ended: nothing more will arrive.
void ws_client::on_dead() {
  finished_ = true;
  stop_timer();
}

void ws_client::on_resolve(beast::error_code ec, const tcp::resolver::results_type& results) {
  if (ec) {
    on_dead();
    return fail(ec, "resolve");
  }
  beast::get_lowest_layer(ws_).expires_after(5s);
  beast::get_lowest_layer(ws_).async_connect(
      results, [this](beast::error_code ec2, const tcp::endpoint& ep) { on_connect(ec2, ep); });
}

void ws_client::on_connect(beast::error_code ec, const tcp::endpoint& ep) {
  if (ec) {
    on_dead();
    return fail(ec, "connect");
  }
  // Input messages are tiny; Nagle's algorithm would hold them back for an ack.
  beast::get_lowest_layer(ws_).socket().set_option(tcp::no_delay(true), ec);
  // The websocket stream has its own timeouts from here on.
  beast::get_lowest_layer(ws_).expires_never();
  ws_.set_option(websocket::stream_base::timeout::suggested(beast::role_type::client));
  ws_.set_option(websocket::stream_base::decorator([agent = cfg_.user_agent](websocket::request_type& req) {
    req.set(beast::http::field::user_agent, agent);
  }));
  ws_.read_message_max(64u << 20);
  ws_.text(true);
  host_header_ = cfg_.where.host + ":" + std::to_string(ep.port());
  ws_.async_handshake(host_header_, cfg_.where.path, [this](beast::error_code ec2) { on_handshake(ec2); });
}

void ws_client::on_handshake(beast::error_code ec) {
  if (ec) {
    on_dead();
    return fail(ec, "handshake");
  }
  open_ = true;
  if (closing_) {
    do_read();  // Reads the close reply, then ends.
    return do_close();
  }
  json::object hello{{"type", "hello"},
                     {"protocol", 1},
                     {"session", cfg_.where.session},
                     {"token", viewer_ ? cfg_.where.viewer_token : cfg_.where.token},
                     {"name", name_},
                     {"width", cfg_.width},
                     {"height", cfg_.height}};
  if (cfg_.format == "h264") hello["formats"] = json::array{"h264"};
  if (cfg_.format == "auto") hello["formats"] = json::array{"h264", "jpeg"};
  if (cfg_.frame_header > 1) hello["frame_header"] = cfg_.frame_header;
  send(json::serialize(hello));
  do_read();
}

void ws_client::do_read() {
  ws_.async_read(buffer_, [this](beast::error_code ec, std::size_t) { on_read(ec); });
}

std::string ws_client::close_reason() const {
  const auto& reason = ws_.reason();
  return "the server closed the connection (code " + std::to_string(reason.code) +
         (reason.reason.empty() ? ""
                                : ", \"" + std::string(reason.reason.data(), reason.reason.size()) + "\"") +
         ")";
}

void ws_client::on_read(beast::error_code ec) {
  if (ec) {
    on_dead();
    if (ec == websocket::error::closed && !closing_) fail(close_reason());
    return fail(ec, "read");
  }
  const auto now = clock_type::now();
  if (ws_.got_binary())
    on_binary({static_cast<const std::uint8_t*>(buffer_.cdata().data()), buffer_.size()}, now);
  else
    on_text({static_cast<const char*>(buffer_.cdata().data()), buffer_.size()}, now);
  buffer_.consume(buffer_.size());
  do_read();
}

void ws_client::on_text(std::string_view text, clock_type::time_point now) {
  beast::error_code ec;
  json::value v = json::parse(text, ec);
  if (ec || !v.is_object()) return problem("server sent a text message that is not a JSON object");
  const auto& o = v.as_object();
  const std::string type = json_string(o, "type");
  if (type.empty()) return problem("server message without a \"type\"");
  if (type != "welcome") return on_message(type, o, text, now);
  if (joined_) return problem("second welcome");
  joined_ = true;
  const char* want_role = viewer_ ? "viewer" : "editor";
  if (const auto* role = o.if_contains("role"); !role || !role->is_string() || role->as_string() != want_role)
    problem(std::string("welcome role is not \"") + want_role + "\" (" +
            (role ? json::serialize(*role) : std::string("absent")) + ")");
  json::object view{{"type", "view"},
                    {"width", cfg_.width},
                    {"height", cfg_.height},
                    {"quality", cfg_.quality},
                    {"max_fps", cfg_.max_fps}};
  // "auto" leaves the format to the server.
  if (cfg_.format != "auto") view["format"] = cfg_.format;
  send(json::serialize(view));
  on_welcome(o, now);
}

void ws_client::on_binary(std::span<const std::uint8_t> message, clock_type::time_point now) {
  if (!joined_) problem("binary frame before welcome");
  const auto h = checker_.check(message, seq_, cfg_.width, cfg_.height, cfg_.format,
                                [this](std::string text) { problem(std::move(text)); });
  if (!h) return;
  ++frames_seen_;
  if (!closing_) send(R"({"type":"ack","frame":)" + std::to_string(h->frame) + "}");
  on_image(*h, message.subspan(server::header_bytes(*h)));
  on_frame(*h, message.size(), now);
}

void ws_client::send(std::string message) {
  if (closing_ && close_started_) return;
  queue_.push_back(std::move(message));
  if (!writing_) do_write();
}

void ws_client::do_write() {
  writing_ = true;
  ws_.async_write(net::buffer(queue_.front()), [this](beast::error_code ec, std::size_t) { on_write(ec); });
}

void ws_client::on_write(beast::error_code ec) {
  writing_ = false;
  if (ec) return fail(ec, "write");
  queue_.pop_front();
  if (!queue_.empty()) return do_write();
  if (closing_) do_close();
}

void ws_client::do_close() {
  if (close_started_) return;
  close_started_ = true;
  ws_.async_close(websocket::close_code::normal, [this](beast::error_code ec) {
    if (ec) force_close();
  });
}

// ---------------------------------------------------------------------------------
// The group.

void client_group::start() {
  for (auto* c : clients_) c->start();
}

void client_group::when_ready(std::chrono::seconds limit, std::function<void()> ready,
                              std::function<void(std::string)> failed) {
  poll_ready(clock_type::now() + limit, limit, std::move(ready), std::move(failed));
}

void client_group::poll_ready(clock_type::time_point deadline, std::chrono::seconds limit,
                              std::function<void()> ready, std::function<void(std::string)> failed) {
  const bool all_ready = std::all_of(clients_.begin(), clients_.end(), [](auto* c) { return c->ready(); });
  const bool any_failed =
      std::any_of(clients_.begin(), clients_.end(), [](auto* c) { return !c->failure_text().empty(); });
  if (all_ready) return ready();
  if (any_failed || clock_type::now() > deadline) {
    failed(any_failed
               ? "a client failed while joining"
               : "not every client joined and got a frame within " + std::to_string(limit.count()) + " s");
    return close_all();
  }
  call_after(timer_, 20ms, [this, deadline, limit, ready = std::move(ready), failed = std::move(failed)] {
    poll_ready(deadline, limit, ready, failed);
  });
}

void client_group::close_all() {
  for (auto* c : clients_) c->close();
  poll_closed(clock_type::now() + 3s);
}

void client_group::poll_closed(clock_type::time_point deadline) {
  if (std::all_of(clients_.begin(), clients_.end(), [](auto* c) { return c->finished(); })) return;
  if (clock_type::now() > deadline) {
    for (auto* c : clients_) c->force_close();
    return;
  }
  call_after(timer_, 20ms, [this, deadline] { poll_closed(deadline); });
}

}  // namespace roomcast::bench
