#pragma once

// One run of roomcast-latency: N clients for warm-up + S seconds against one
// server, and what they measured.

#include <sys/types.h>

#include <cstddef>
#include <cstdint>
#include <string>
#include <vector>

#include "bench/latency/latency_client.hpp"
#include "bench/support/bench_support.hpp"

namespace roomcast::bench::latency {

struct run_plan {
  int clients;
  int width;
  int height;
};

// Samples in milliseconds: how many, the median, the 99th percentile (nearest
// rank) and the largest.
struct spread {
  std::size_t samples = 0;
  double p50 = 0, p99 = 0, max = 0;
};

struct run_result {
  run_plan plan;
  double seconds = 0;
  spread latency;  // --scenario input: every client's; edit: the viewers' fresh samples
  double fps_mean = 0, fps_min = 0;
  double render_ms = 0, encode_ms = 0, kib_per_frame = 0;
  double mbit_s = 0;      // received per client, headers included
  frame_quality quality;  // --ssim: client 0's frames against a lossless render
  std::uint64_t timeouts = 0;
  std::uint64_t server_errors = 0;
  cpu_use cpu;  // the server's is unknown (-1) for a server at --url
  std::vector<std::string> notes;
  std::vector<std::string> failures;
  // --scenario edit (plan.clients is the editor and the viewers).
  double editor_fps = 0;
  std::vector<double> viewer_fps;
  double edits_sent_per_s = 0, edits_applied_per_s = 0;
  spread first;
  std::uint64_t missed = 0;  // viewer x edit pairs without a fresh frame before the end
  std::string model;         // the id of the moved model
};

// `server_pid` is 0 when the server is not one this tool started.
run_result run_once(const run_plan& plan, const run_config& base, double warmup_s, double seconds_s,
                    pid_t server_pid);

}  // namespace roomcast::bench::latency
