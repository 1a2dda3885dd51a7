// roomcast-link: a TCP proxy that behaves like a slower, longer link, for
// measuring the stream as a remote client sees it. Each direction of each
// connection gets a bottleneck of --rate Mbit/s (bytes leave it no faster)
// followed by --delay ms of one-way delay; what waits in the bottleneck is
// bounded by --buffer-kb, beyond which the proxy stops reading (TCP's own
// flow control pushes back, nothing is lost). Like `tc tbf` plus a delay,
// without needing a network namespace.
//
//   build/release/bench/roomcast-link --listen 9000 --target 127.0.0.1:8080
//       --delay 50 --rate 10 [--up-rate 10] [--buffer-kb 256] [--low-rate 2]
//
// With --low-rate, SIGUSR1 lowers the server-to-client rate to it and SIGUSR2
// lifts it back to --rate, for a link that changes mid-run.

#include <algorithm>
#include <array>
#include <chrono>
#include <csignal>
#include <cstdio>
#include <deque>
#include <memory>
#include <string>
#include <vector>

#include <CLI/CLI.hpp>
#include <boost/asio.hpp>

#include "bench/support/bench_support.hpp"

namespace {

namespace asio = boost::asio;
using tcp = asio::ip::tcp;
using clock_type = std::chrono::steady_clock;

struct shape {
  clock_type::duration delay{};
  double bytes_per_second = 0;  // 0: no limit
  std::size_t buffer_bytes = 256 * 1024;
};

// One direction: reads from `from`, writes to `to` once each chunk has
// crossed the bottleneck and the delay.
class pump : public std::enable_shared_from_this<pump> {
 public:
  pump(std::shared_ptr<tcp::socket> from, std::shared_ptr<tcp::socket> to, std::shared_ptr<const shape> s)
      : from_(std::move(from)), to_(std::move(to)), shape_(std::move(s)), timer_(from_->get_executor()) {}

  void start() { read(); }

 private:
  struct chunk {
    std::vector<char> bytes;
    clock_type::time_point due;
  };

  void read() {
    if (reading_ || queued_ >= shape_->buffer_bytes || closed_) return;
    reading_ = true;
    from_->async_read_some(asio::buffer(buf_), [self = shared_from_this()](auto ec, std::size_t n) {
      self->reading_ = false;
      if (ec) return self->close();
      self->arrived(n);
    });
  }

  void arrived(std::size_t n) {
    const auto now = clock_type::now();
    auto leaves = std::max(now, link_free_);
    if (shape_->bytes_per_second > 0)
      leaves += std::chrono::duration_cast<clock_type::duration>(
          std::chrono::duration<double>(double(n) / shape_->bytes_per_second));
    link_free_ = leaves;
    queue_.push_back({std::vector<char>(buf_.begin(), buf_.begin() + long(n)), leaves + shape_->delay});
    queued_ += n;
    if (queue_.size() == 1 && !writing_) schedule();
    read();
  }

  void schedule() {
    if (queue_.empty() || writing_) return;
    timer_.expires_at(queue_.front().due);
    timer_.async_wait([self = shared_from_this()](auto ec) {
      if (!ec) self->write();
    });
  }

  void write() {
    writing_ = true;
    asio::async_write(*to_, asio::buffer(queue_.front().bytes),
                      [self = shared_from_this()](auto ec, std::size_t) {
                        self->writing_ = false;
                        if (ec) return self->close();
                        self->queued_ -= self->queue_.front().bytes.size();
                        self->queue_.pop_front();
                        if (self->closed_ && self->queue_.empty()) {
                          boost::system::error_code ignored;
                          self->to_->shutdown(tcp::socket::shutdown_send, ignored);
                          return;
                        }
                        self->schedule();
                        self->read();
                      });
  }

  void close() {
    closed_ = true;
    boost::system::error_code ignored;
    // What was read is still delivered before the other side hears of the end.
    if (queue_.empty() && !writing_) to_->shutdown(tcp::socket::shutdown_send, ignored);
    from_->close(ignored);
  }

  std::shared_ptr<tcp::socket> from_, to_;
  std::shared_ptr<const shape> shape_;  // the link's, changed by signals at run time
  asio::steady_timer timer_;
  std::array<char, 16384> buf_{};
  std::deque<chunk> queue_;
  std::size_t queued_ = 0;
  bool reading_ = false, writing_ = false, closed_ = false;
  clock_type::time_point link_free_{};
};

using shared_shape = std::shared_ptr<shape>;

void accept(tcp::acceptor& acceptor, const tcp::endpoint& target, shared_shape down, shared_shape up) {
  acceptor.async_accept([&, target, down, up](auto ec, tcp::socket client) {
    if (!ec) {
      auto c = std::make_shared<tcp::socket>(std::move(client));
      auto s = std::make_shared<tcp::socket>(acceptor.get_executor());
      s->async_connect(target, [c, s, down, up](auto cec) {
        if (cec) return;
        c->set_option(tcp::no_delay(true));
        s->set_option(tcp::no_delay(true));
        std::make_shared<pump>(s, c, down)->start();
        std::make_shared<pump>(c, s, up)->start();
      });
    }
    accept(acceptor, target, down, up);
  });
}

// SIGUSR1 lowers the server-to-client rate to `low`, SIGUSR2 lifts it back
// to `high`, for every connection at once (a link that changes mid-run).
void switch_rates(asio::signal_set& signals, shared_shape down, double high, double low) {
  signals.async_wait([&signals, down, high, low](auto ec, int signal) {
    if (ec) return;
    down->bytes_per_second = signal == SIGUSR1 ? low : high;
    std::printf("roomcast-link: %.1f Mbit/s down\n", down->bytes_per_second * 8 / 1e6);
    std::fflush(stdout);
    switch_rates(signals, down, high, low);
  });
}

int run(int argc, char** argv) {
  CLI::App app{"roomcast-link"};
  int listen = 0, delay_ms = 0, buffer_kb = 256;
  double rate = 0, up_rate = -1, low_rate = 0;
  std::string target = "127.0.0.1:8080";
  app.add_option("--listen", listen, "port to listen on (127.0.0.1); 0 picks a free one, printed")
      ->required()
      ->check(CLI::Range(0, 65535));
  app.add_option("--target", target, "host:port of the server");
  app.add_option("--delay", delay_ms, "one-way delay in ms, each direction")->check(CLI::Range(0, 10000));
  app.add_option("--rate", rate, "server-to-client Mbit/s (0: no limit)")->check(CLI::Range(0.0, 100000.0));
  app.add_option("--up-rate", up_rate, "client-to-server Mbit/s (default: --rate)");
  app.add_option("--low-rate", low_rate, "server-to-client Mbit/s after SIGUSR1 (SIGUSR2: --rate again)")
      ->check(CLI::Range(0.0, 100000.0));
  app.add_option("--buffer-kb", buffer_kb, "bytes waiting in the bottleneck, at most")
      ->check(CLI::Range(16, 65536));
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    return app.exit(e);
  }
  const auto colon = target.rfind(':');
  if (colon == std::string::npos) throw roomcast::bench::failure{"--target: must be host:port"};
  asio::io_context ioc;
  tcp::resolver resolver(ioc);
  const tcp::endpoint to = *resolver.resolve(target.substr(0, colon), target.substr(colon + 1)).begin();
  auto down = std::make_shared<shape>(
      shape{std::chrono::milliseconds(delay_ms), rate * 1e6 / 8, std::size_t(buffer_kb) * 1024});
  auto up = std::make_shared<shape>(*down);
  if (up_rate >= 0) up->bytes_per_second = up_rate * 1e6 / 8;
  tcp::acceptor acceptor(ioc, tcp::endpoint(asio::ip::make_address("127.0.0.1"), std::uint16_t(listen)));
  accept(acceptor, to, down, up);
  asio::signal_set signals(ioc, SIGUSR1, SIGUSR2);
  if (low_rate > 0) switch_rates(signals, down, rate * 1e6 / 8, low_rate * 1e6 / 8);
  std::printf("roomcast-link: 127.0.0.1:%d -> %s, %d ms each way, %.1f Mbit/s down\n",
              int(acceptor.local_endpoint().port()), target.c_str(), delay_ms, rate);
  std::fflush(stdout);
  ioc.run();
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  return roomcast::bench::run_tool("roomcast-link", [&] { return run(argc, argv); });
}
