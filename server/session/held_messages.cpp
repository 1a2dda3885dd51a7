#include "server/session/held_messages.hpp"

#include <algorithm>

namespace roomcast::server {

void held_messages::start_at(std::uint64_t durable) {
  std::lock_guard lock(mutex_);
  durable_ = durable;
}

void held_messages::hold(message m) {
  std::lock_guard lock(mutex_);
  if (queue_.empty() && m.op_seq <= durable_) return send(m);
  queue_.push_back(std::move(m));
}

void held_messages::release(std::uint64_t durable) {
  std::lock_guard lock(mutex_);
  durable_ = std::max(durable_, durable);
  send_due(durable_);
}

void held_messages::send_due(std::uint64_t durable) {
  while (!queue_.empty() && queue_.front().op_seq <= durable) {
    send(queue_.front());
    queue_.pop_front();
  }
}

void held_messages::send(const message& m) {
  for (const auto& to : m.to)
    if (auto c = to.lock()) c->deliver_text(m.text, false);
}

}  // namespace roomcast::server
