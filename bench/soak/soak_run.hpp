#pragma once

// The soak itself: every client joins, walks or edits for the given seconds while
// the server's memory is sampled each second, then the soak drains (every edit
// answered, every client up to date) and the clients close.

#include <sys/types.h>

#include <array>
#include <functional>
#include <memory>
#include <string>
#include <vector>

#include <boost/asio.hpp>

#include "bench/soak/soak_client.hpp"
#include "bench/support/bench_support.hpp"

namespace roomcast::bench::soak {

struct memory_sample {
  double t;       // seconds since the soak began
  long long rss;  // KiB
};

struct soak_result {
  double seconds = 0;
  bool all_joined = false;
  std::string join_failure;
  std::vector<memory_sample> rss;
  long long rss_at_start = -1, rss_max = -1, rss_last = -1;  // sampled, KiB
  long long hwm_end = -1, rss_end = -1;                      // /proc at the end, KiB
  cpu_use cpu;
  std::array<double, 3> load_start{}, load_end{};
  double drain_seconds = 0;
  bool drained = false;
};

using client_list = std::vector<std::unique_ptr<soak_client>>;

// Runs the soak with `clients`, made on `ioc`, against the server `server_pid`;
// `server_alive` says whether it still runs.
soak_result run_soak(client_list& clients, boost::asio::io_context& ioc, soak_phase& phase, double seconds,
                     pid_t server_pid, const std::function<bool()>& server_alive);

}  // namespace roomcast::bench::soak
