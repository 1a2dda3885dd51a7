#pragma once

#include <chrono>
#include <cstdint>
#include <string>

namespace roomcast::server {

// One object an editor holds (docs/editing.md "Edit locks"). A participant
// keeps the ones it holds; edit_locks decides who may take and edit what.
struct held_lock {
  std::string object;      // an object's id
  std::uint64_t hold = 0;  // the lock request that took it: edits under one hold are one undo step
  std::chrono::steady_clock::time_point last{};  // taken, renewed or edited by the holder
};

}  // namespace roomcast::server
