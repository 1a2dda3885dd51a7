#pragma once

#include <cstdint>
#include <filesystem>
#include <functional>
#include <limits>
#include <memory>
#include <optional>
#include <string>

#include "common/result.hpp"
#include "level/level.hpp"
#include "level/session_store.hpp"
#include "server/session/journal_flusher.hpp"

namespace roomcast::server {

// How a session keeps its state on disk (level::session_store): every op's
// record is handed to the journal's flusher (journal_flusher: group commit
// on a thread of its own), a snapshot replaces the journal every so many
// records, at a new level and at a clean stop, and the session hears when
// the disk holds each op (flushed()), which is when it may announce it.
// When something cannot be written, editing turns off for good: records
// already written stay, and nobody hears of an edit the disk does not hold.
// Used on the session's strand only, but for the flushed handler, which runs
// on the flusher's thread.
class session_persistence {
 public:
  // Called once, when editing turns off, with the message that says why.
  using off_handler = std::function<void(const std::string& read_only)>;
  using flushed_handler = journal_flusher::flushed_handler;

  // Snapshots name the level file relative to `levels_root`. Until attach(),
  // edits live in memory only.
  session_persistence(std::string session, std::filesystem::path levels_root, off_handler on_off);

  // Writes to `store`, whose snapshot is at op_seq, from now on, a snapshot
  // every `snapshot_every` records; `flushed` is told on the flusher's
  // thread how far the disk holds the ops (the session posts it to its
  // strand and calls flushed() there). Without a store, editing turns off
  // because of `failure`.
  void attach(std::unique_ptr<level::session_store> store, std::size_t snapshot_every,
              const std::string& failure, std::uint64_t op_seq, flushed_handler flushed);

  // Whether there is a store to write.
  bool stored() const { return flusher_ != nullptr; }
  // Why editing is off; empty while it is on.
  const std::string& read_only() const { return read_only_; }
  // The last op the disk holds, as last heard: every op while there is no store.
  std::uint64_t durable_seq() const {
    return flusher_ ? durable_ : std::numeric_limits<std::uint64_t>::max();
  }

  // Hands one journal record over; false when editing is off.
  bool append(const level::journal_record& record);
  // After op number op_seq: a snapshot once snapshot_every records are in the journal.
  void after_op(std::uint64_t op_seq, const level::level_doc& level,
                const std::optional<std::filesystem::path>& level_file);
  // The state as of op_seq, in place of the journal, handed over; false when
  // editing is off. The previous snapshot stays until the new one is whole.
  bool write_snapshot(std::uint64_t op_seq, const level::level_doc& level,
                      const std::optional<std::filesystem::path>& level_file);
  // A clean stop leaves an empty journal: the next start reads one file.
  // Waits until the disk holds everything handed over.
  void at_stop(std::uint64_t op_seq, const level::level_doc& level,
               const std::optional<std::filesystem::path>& level_file);
  // Waits until the disk holds (or refused) everything handed over, and
  // takes in how far it got (as flushed() would).
  void drain();
  // What the flushed handler said, on the strand: ops up to `durable` are on
  // the disk; an error turns editing off.
  void flushed(std::uint64_t durable, const std::string& error);
  // The session's name and tokens (a new link); true without a store.
  result<bool> write_meta(const std::string& editor_token, const std::string& viewer_token);

 private:
  void turn_off(const std::string& why);

  std::string session_;
  std::filesystem::path levels_root_;
  off_handler on_off_;
  std::unique_ptr<journal_flusher> flusher_;
  std::size_t snapshot_every_ = 1000;
  std::size_t records_ = 0;  // handed over since the last snapshot
  std::uint64_t durable_ = 0;
  std::string read_only_;
};

}  // namespace roomcast::server
