#pragma once

#include <chrono>
#include <cstdint>
#include <functional>
#include <optional>
#include <string>
#include <vector>

#include "server/session/participants.hpp"

namespace roomcast::server {

// Edit locks: while an editor holds an object, nobody else's edit may change
// it. The locks live in each participant (`participant::locks`, so presence
// and leaving see them); this decides who may take and edit what, numbers
// holds and expires idle locks. No clock or timer of its own: time comes
// from the function it is given, and the session arms a timer for
// next_expiry(). Used on the session's strand only.
class edit_locks {
 public:
  using clock = std::chrono::steady_clock;
  using now_function = std::function<clock::time_point()>;
  static constexpr auto default_idle = std::chrono::milliseconds(5000);

  explicit edit_locks(now_function now = clock::now, std::chrono::milliseconds idle = default_idle)
      : now_(std::move(now)), idle_(idle) {}
  void set_idle(std::chrono::milliseconds idle) { idle_ = idle; }

  // "m3 is being edited by Ann" for the first of `objects` someone other
  // than `by` holds; nothing when `by` may change them all.
  static std::optional<std::string> refusal(const std::vector<participant>& list, const std::string& by,
                                            const std::vector<std::string>& objects);
  // The same for one participant (fleet mode: one of another node's).
  static std::optional<std::string> refusal(const participant& holder, const std::string& by,
                                            const std::vector<std::string>& objects);
  // `p` takes `objects` (refusal() said yes): those already held are
  // renewed and keep their hold, the others share a new one.
  void lock(participant& p, const std::vector<std::string>& objects);
  // Releases `objects`, or all of p's without; false when p held none of them.
  static bool unlock(participant& p, const std::vector<std::string>* objects);
  // p edited `objects`: their locks are renewed. The hold that covers them
  // all, or 0 when they are not all held under one.
  std::uint64_t edited(participant& p, const std::vector<std::string>& objects);
  // Nobody holds `object` any more (it is gone); false when nobody did.
  static bool release(std::vector<participant>& list, const std::string& object);
  // Drops the locks idle for the idle time; false when none was.
  bool expire(std::vector<participant>& list);
  bool expire(participant& p);
  // When the next lock falls idle, if any is held.
  std::optional<clock::time_point> next_expiry(const std::vector<participant>& list) const;
  std::optional<clock::time_point> next_expiry(const participant& p) const;

 private:
  now_function now_;
  std::chrono::milliseconds idle_;
  std::uint64_t next_hold_ = 1;
};

}  // namespace roomcast::server
