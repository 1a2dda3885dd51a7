#pragma once

// What roomcast-soak says at the end: the invariants checked against what every
// client saw, a table of the clients, a summary, the notes, and one JSON line with
// every figure.

#include <string>

#include "bench/soak/soak_client.hpp"
#include "bench/soak/soak_run.hpp"
#include "bench/support/server_process.hpp"

namespace roomcast::bench::soak {

// What the report tells of the soak besides what the clients measured.
struct soak_setup {
  const soak_config& cfg;
  std::string level;
  std::string binary;     // the server's
  std::string json_file;  // where the JSON line is appended too; "" for nowhere
};

// Checks the invariants, stops the server (whether it stops cleanly is one of
// them), prints the report; 0 when every invariant holds, else 1.
int report(const soak_setup& setup, const soak_result& r, const client_list& clients, server_process& server);

}  // namespace roomcast::bench::soak
