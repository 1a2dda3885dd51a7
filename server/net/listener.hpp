#pragma once

#include <memory>

#include <boost/asio/io_context.hpp>
#include <boost/asio/ip/tcp.hpp>
#include <boost/asio/steady_timer.hpp>

#include "server/net/net_state.hpp"
#include "server/net/tls_context.hpp"

namespace roomcast::server {

// Accepts connections and starts an http_session on each, every socket on
// its own strand; with TLS files, a tls_session first (the port then speaks
// HTTPS and WSS only). Lives while an accept is pending, until stop().
class listener : public std::enable_shared_from_this<listener> {
 public:
  // tls: null for plain HTTP.
  listener(boost::asio::io_context& ioc, net_state& state, std::shared_ptr<tls_files> tls = nullptr);

  // Binds and listens; port 0 picks a free one.
  boost::system::error_code open(const boost::asio::ip::tcp::endpoint& endpoint);
  boost::asio::ip::tcp::endpoint local_endpoint() const;
  void run();
  void stop();

 private:
  void fail(boost::system::error_code ec, const char* what);
  void do_accept();
  void on_accept(boost::system::error_code ec, boost::asio::ip::tcp::socket socket);

  boost::asio::io_context& ioc_;
  boost::asio::ip::tcp::acceptor acceptor_;
  boost::asio::steady_timer retry_timer_;  // after an accept error such as EMFILE
  net_state& state_;
  std::shared_ptr<tls_files> tls_;
};

}  // namespace roomcast::server
