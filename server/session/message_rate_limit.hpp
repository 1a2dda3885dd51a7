#pragma once

#include <chrono>
#include <cstdint>
#include <optional>
#include <string>

namespace roomcast::server {

// The rate limit on one client's messages: a token bucket refilled at
// `per_second`, holding twice that, so a client may send that many messages
// a second on average and twice as many in a burst. Lives as long as its
// client_session.
class message_rate_limit {
 public:
  using clock = std::chrono::steady_clock;

  explicit message_rate_limit(double per_second) : rate_(per_second) {}

  // Whether a message may be handled now. When not, the message is counted
  // as dropped and `reply` says whether to tell its sender: always for one
  // with a seq (an edit, a pick), so it knows it was not done, else (keys,
  // look) at most once a second.
  bool take(clock::time_point now, bool has_seq, bool& reply);
  // What the reply says: the rate and how many were dropped so far.
  std::string refusal() const;

 private:
  double rate_;
  double tokens_ = -1;  // negative: full, not yet used
  clock::time_point at_{};
  clock::time_point last_reply_{};
  std::uint64_t dropped_ = 0;
};

}  // namespace roomcast::server
