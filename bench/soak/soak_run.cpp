#include "bench/soak/soak_run.hpp"

#include <algorithm>

namespace roomcast::bench::soak {

namespace net = boost::asio;
using namespace std::chrono_literals;

namespace {

class soak_run {
 public:
  soak_run(client_list& clients, net::io_context& ioc, soak_phase& phase, pid_t server_pid,
           const std::function<bool()>& server_alive)
      : clients_(clients),
        phase_(phase),
        server_pid_(server_pid),
        server_alive_(server_alive),
        timer_(ioc),
        sampler_(ioc),
        group_(ioc) {
    for (auto& c : clients_) group_.add(*c);
  }

  void start(double seconds) {
    group_.start();
    group_.when_ready(
        20s, [this, seconds] { begin(seconds); },
        [this](std::string why) { result_.join_failure = std::move(why); });
  }

  soak_result result() && { return std::move(result_); }

 private:
  void begin(double seconds) {
    // The level as the first client got it: where to walk and what to add.
    const level_box box = box_of(clients_.front()->scene());
    const level_assets assets = assets_of(clients_.front()->scene());
    for (auto& c : clients_) c->set_level(box, assets);
    result_.all_joined = true;
    phase_.measuring = true;
    phase_.start = clock_type::now();
    result_.load_start = load_average();
    cpu_.start(server_pid_);
    sample_each_second();
    for (auto& c : clients_) c->go();
    call_after(timer_, seconds_of(seconds), [this] { finish(); });
  }

  void sample() {
    const long long kib = process_status_kib(server_pid_, "VmRSS");
    if (kib < 0) return;
    result_.rss.push_back({seconds_between(phase_.start, clock_type::now()), kib});
    result_.rss_max = std::max(result_.rss_max, kib);
    result_.rss_last = kib;
    if (result_.rss_at_start < 0) result_.rss_at_start = kib;
  }

  void sample_each_second() {
    // A tick already due when the soak ends cannot be cancelled; it ends the
    // chain here.
    if (!phase_.measuring) return;
    sample();
    call_after(sampler_, 1s, [this] { sample_each_second(); });
  }

  void finish() {
    phase_.measuring = false;
    phase_.end = clock_type::now();
    result_.seconds = seconds_between(phase_.start, phase_.end);
    sample();
    sampler_.cancel();
    result_.cpu = cpu_.stop(result_.seconds);
    result_.load_end = load_average();
    for (auto& c : clients_) c->halt();
    drain_start_ = clock_type::now();
    drain(drain_start_ + 10s);
  }

  // After the soak, until every edit is answered and every client has every op.
  void drain(clock_type::time_point deadline) {
    std::uint64_t last = 0;
    for (auto& c : clients_) last = std::max(last, c->stats().last_op_seq);
    const bool done = std::all_of(clients_.begin(), clients_.end(), [&](auto& c) {
      return !c->finished() && c->settled() && c->stats().last_op_seq == last;
    });
    const bool hopeless =
        std::all_of(clients_.begin(), clients_.end(), [](auto& c) { return c->finished(); });
    if (!done && !hopeless && clock_type::now() <= deadline && server_alive_())
      return call_after(timer_, 20ms, [this, deadline] { drain(deadline); });
    result_.drained = done;
    result_.drain_seconds = seconds_between(drain_start_, clock_type::now());
    // The memory now, before the clients go.
    result_.hwm_end = process_status_kib(server_pid_, "VmHWM");
    result_.rss_end = process_status_kib(server_pid_, "VmRSS");
    for (auto& c : clients_) c->count_unanswered();
    group_.close_all();
  }

  client_list& clients_;
  soak_phase& phase_;
  const pid_t server_pid_;
  const std::function<bool()>& server_alive_;
  net::steady_timer timer_;
  net::steady_timer sampler_;
  client_group group_;
  cpu_meter cpu_;
  clock_type::time_point drain_start_{};
  soak_result result_;
};

}  // namespace

soak_result run_soak(client_list& clients, net::io_context& ioc, soak_phase& phase, double seconds,
                     pid_t server_pid, const std::function<bool()>& server_alive) {
  soak_run run(clients, ioc, phase, server_pid, server_alive);
  run.start(seconds);
  ioc.run();
  return std::move(run).result();
}

}  // namespace roomcast::bench::soak
