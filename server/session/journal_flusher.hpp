#pragma once

#include <condition_variable>
#include <cstdint>
#include <functional>
#include <memory>
#include <mutex>
#include <optional>
#include <string>
#include <thread>
#include <vector>

#include "level/level.hpp"
#include "level/session_store.hpp"

namespace roomcast::server {

// Group commit for a session's store, on a thread of its own: the session
// hands records and snapshots over and goes on; the thread writes whatever
// has arrived since its last flush with one write(2), flushes it with one
// fdatasync, and says how far the disk holds the session's ops. Records that
// arrive while a flush runs share the next one, so a record waits at most
// about one flush and the rate of ops is not bounded by the flush's time.
// Everything is written in the order it was handed over (a snapshot after
// the records before it). Once the disk refuses a write or a flush, nothing
// more is written: every later call is answered with the same error.
class journal_flusher {
 public:
  // After each flush, on the flusher's thread: ops up to `durable` are on
  // the disk; a non-empty `error` says why nothing after it will be.
  using flushed_handler = std::function<void(std::uint64_t durable, const std::string& error)>;

  // `durable` is the op number the store's snapshot is at.
  journal_flusher(std::unique_ptr<level::session_store> store, std::uint64_t durable,
                  flushed_handler flushed);
  // Writes and flushes what was handed over, then stops the thread.
  ~journal_flusher();
  journal_flusher(const journal_flusher&) = delete;
  journal_flusher& operator=(const journal_flusher&) = delete;

  void append(level::journal_record record);
  // The level as of op_seq in place of the journal (the store's write_snapshot).
  void snapshot(std::uint64_t op_seq, std::optional<std::string> level_file, level::level_doc level);
  // Waits until everything handed over is on the disk or refused.
  void drain();
  // How far the disk holds the ops, and why it stopped (empty while it has not).
  std::uint64_t durable() const;
  std::string error() const;
  // For session.json, which is written whole beside the journal (write_meta
  // touches nothing the thread uses).
  level::session_store& store() { return *store_; }

 private:
  struct snapshot_job {
    std::optional<std::string> level_file;
    level::level_doc level;
  };
  struct job {
    std::uint64_t op_seq = 0;
    std::optional<level::journal_record> record;  // or, without one, a snapshot
    std::optional<snapshot_job> snapshot;
  };
  void run();
  // Writes one batch and flushes it; the error, or empty.
  std::string write_batch(std::vector<job>& batch);

  std::unique_ptr<level::session_store> store_;
  flushed_handler flushed_;
  mutable std::mutex mutex_;
  std::condition_variable wake_, idle_;
  std::vector<job> queue_;
  bool busy_ = false;
  bool stopping_ = false;
  std::uint64_t durable_ = 0;
  std::string error_;
  std::thread thread_;
};

}  // namespace roomcast::server
