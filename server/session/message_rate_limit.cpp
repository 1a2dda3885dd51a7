#include "server/session/message_rate_limit.hpp"

#include <algorithm>

namespace roomcast::server {

bool message_rate_limit::take(clock::time_point now, bool has_seq, bool& reply) {
  const double burst = 2 * rate_;
  if (tokens_ < 0) tokens_ = burst;
  tokens_ = std::min(burst, tokens_ + rate_ * std::chrono::duration<double>(now - at_).count());
  at_ = now;
  reply = false;
  if (tokens_ >= 1) {
    tokens_ -= 1;
    return true;
  }
  ++dropped_;
  if (has_seq || now - last_reply_ >= std::chrono::seconds(1)) {
    last_reply_ = now;
    reply = true;
  }
  return false;
}

std::string message_rate_limit::refusal() const {
  return "more than " + std::to_string(int(rate_)) + " messages a second: " + std::to_string(dropped_) +
         " dropped so far";
}

}  // namespace roomcast::server
