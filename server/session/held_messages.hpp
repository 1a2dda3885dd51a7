#pragma once

#include <cstdint>
#include <deque>
#include <limits>
#include <memory>
#include <mutex>
#include <optional>
#include <string>
#include <vector>

#include "server/session/session_client.hpp"

namespace roomcast::server {

// The messages of a session that wait for the disk, in the order the
// session made them: an "applied" until the disk holds its op, and the
// answers made after it, which keep their place behind it. The session holds
// them on its strand; the journal's flusher releases them from its own
// thread as soon as a flush ends (session_client::deliver_text posts), so an
// op's announcement waits for the flush and nothing else.
class held_messages {
 public:
  struct message {
    std::uint64_t op_seq =
        0;  // the op an applied announces; 0: an answer, which waits for nothing of its own
    std::vector<std::weak_ptr<session_client>> to;
    std::weak_ptr<session_client> sender;  // an applied's: told instead when the disk refuses the op
    std::optional<std::uint32_t> re;
    std::shared_ptr<const std::string> text;
  };

  // Ops up to `durable` are on the disk already (none: no disk to wait for).
  void start_at(std::uint64_t durable);
  // Sends `m` now when nothing waits before it and its op is on the disk;
  // else holds it.
  void hold(message m);
  // The disk holds the ops up to `durable`: what waited for them goes out.
  void release(std::uint64_t durable);
  // The disk refused everything after `durable`: what waited for it goes
  // out, the senders of later ops get `refusal(op_seq, re)` instead of their
  // applied, and nothing waits any more.
  template <class F>
  void refuse_after(std::uint64_t durable, F&& refusal) {
    std::lock_guard lock(mutex_);
    durable_ = std::numeric_limits<std::uint64_t>::max();
    send_due(durable);
    for (message& m : queue_) {
      if (m.op_seq > durable) {
        m.to = {m.sender};
        m.text = std::make_shared<const std::string>(refusal(m.op_seq, m.re));
      }
      send(m);
    }
    queue_.clear();
  }

 private:
  static void send(const message& m);
  void send_due(std::uint64_t durable);

  std::mutex mutex_;
  std::deque<message> queue_;
  std::uint64_t durable_ = std::numeric_limits<std::uint64_t>::max();
};

}  // namespace roomcast::server
