#include "server/net/listener.hpp"

#include <spdlog/spdlog.h>
#include <boost/asio/post.hpp>
#include <boost/asio/strand.hpp>
#include <boost/beast/core/bind_handler.hpp>

#include "server/net/boost_names.hpp"
#include "server/net/http_session.hpp"
#include "server/net/tls_session.hpp"

namespace roomcast::server {

using tcp = asio::ip::tcp;

listener::listener(asio::io_context& ioc, net_state& state, std::shared_ptr<tls_files> tls)
    : ioc_(ioc),
      acceptor_(asio::make_strand(ioc)),
      retry_timer_(acceptor_.get_executor()),
      state_(state),
      tls_(std::move(tls)) {}

boost::system::error_code listener::open(const tcp::endpoint& endpoint) {
  boost::system::error_code ec;
  acceptor_.open(endpoint.protocol(), ec);
  if (!ec) acceptor_.set_option(asio::socket_base::reuse_address(true), ec);
  if (!ec) acceptor_.bind(endpoint, ec);
  if (!ec) acceptor_.listen(asio::socket_base::max_listen_connections, ec);
  return ec;
}

tcp::endpoint listener::local_endpoint() const {
  boost::system::error_code ec;
  return acceptor_.local_endpoint(ec);
}

void listener::run() {
  do_accept();
}

void listener::stop() {
  asio::post(acceptor_.get_executor(), [self = shared_from_this()] {
    boost::system::error_code ec;
    self->acceptor_.close(ec);
    self->retry_timer_.cancel();
  });
}

void listener::fail(boost::system::error_code ec, const char* what) {
  if (ec == asio::error::operation_aborted) return;
  spdlog::warn("listener: {}: {}", what, ec.message());
}

void listener::do_accept() {
  acceptor_.async_accept(asio::make_strand(ioc_),
                         boost::beast::bind_front_handler(&listener::on_accept, shared_from_this()));
}

void listener::on_accept(boost::system::error_code ec, tcp::socket socket) {
  if (ec == asio::error::operation_aborted || !acceptor_.is_open()) return;
  if (ec) {
    // E.g. out of file descriptors: try again soon rather than spin.
    fail(ec, "accept");
    retry_timer_.expires_after(std::chrono::milliseconds(100));
    retry_timer_.async_wait([self = shared_from_this()](boost::system::error_code e) {
      if (!e && self->acceptor_.is_open()) self->do_accept();
    });
    return;
  }
  // Frames go out as several WebSocket fragments; with Nagle's algorithm the
  // kernel would hold all but the first until the client's delayed ack, which
  // adds tens of milliseconds to every frame. Input latency matters more here.
  boost::system::error_code ignored;
  socket.set_option(tcp::no_delay(true), ignored);
  if (tls_)
    std::make_shared<tls_session>(std::move(socket), tls_, state_)->run();
  else
    std::make_shared<http_session>(flex_stream(beast::tcp_stream(std::move(socket))), beast::flat_buffer(),
                                   state_)
        ->run();
  do_accept();
}

}  // namespace roomcast::server
