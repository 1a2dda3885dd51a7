#pragma once

#include <cstdint>
#include <filesystem>
#include <memory>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include <boost/json/object.hpp>

#include "common/result.hpp"
#include "level/asset_store.hpp"
#include "level/edit_ops.hpp"
#include "level/level.hpp"

namespace roomcast::level {

// A session's folder in the state folder, which lets it outlive the server:
//
//   session.json   its name and tokens (so that links keep working)
//   snapshot.json  the level at some op number: {"op_seq", "level_file", "level"}
//   journal        every op applied since, one record per line
//
// A journal record is "<crc32 of the JSON, 8 hex digits> <JSON>\n", the JSON
// being {"op_seq","by","op"} with the op as broadcast in "applied", and the
// maker's "name" and the time "at" (ms since 1970) when known. A record
// is written whole before its op is announced; a record cut short by a crash
// (no newline, or a checksum that does not match) is dropped when the
// folder is read, never applied in part. A snapshot is written beside the
// old one and renamed over it; only then is the journal emptied, and records
// at or below the snapshot's op number are skipped, so a crash between the
// two loses nothing and applies nothing twice.

struct journal_record {
  std::uint64_t op_seq = 0;
  std::string by;  // the client id that made it
  boost::json::object op;
  std::optional<std::uint32_t> re;  // the seq of the edit message it answers (a fleet's log has it)
  std::string name;                 // the maker's name then (the history shows it); may be empty
  std::int64_t at_ms = 0;           // when, in milliseconds since 1970 (UTC); 0: not known
  // What the op did to its maker's undo history, as the session that decided
  // it says (a fleet's replicas keep everyone's history by it): "edit" (a new
  // step), "merge" (joined the maker's last step), "undo" or "redo"; empty
  // for an op that is no step (save_level, load_level).
  std::string step;
};

// What a session's folder holds.
struct stored_session {
  std::string name;
  std::string editor_token, viewer_token;
  std::optional<std::string> level_file;  // relative to the levels folder; none for a bare OBJ
  level_doc level;                        // the snapshot's; asset paths relative to the levels folder
  std::uint64_t op_seq = 0;               // the snapshot's
  std::vector<journal_record> records;    // after the snapshot, in order, without gaps
  std::vector<std::string> warnings;      // records dropped, and why
};

// Reads a session's folder. Fails when session.json or snapshot.json is
// missing or unreadable; a damaged journal tail is dropped with a warning.
result<stored_session> read_session_folder(const std::filesystem::path& dir);

// A session's state after replaying its journal onto its snapshot: the ops
// go through apply_edit as the session applied them (their ids included),
// and save_level records set the name and file. Stops at the first record
// that no longer applies (an asset since removed), with a warning.
struct replayed_session {
  level_doc level;
  std::optional<std::string> level_file;
  std::uint64_t op_seq = 0;
  std::size_t replayed = 0;
  std::vector<std::string> warnings;
};
replayed_session replay(stored_session stored, id_counters& ids, const edit_context& ctx);

// Writes a session's folder and appends to its journal. Not thread-safe: a
// session uses it from its journal's flusher thread (write_meta excepted,
// which touches nothing else).
class session_store {
 public:
  // Makes the folder if needed and opens (or creates) its journal for appending.
  static result<std::unique_ptr<session_store>> open(const std::filesystem::path& dir);
  ~session_store();
  session_store(const session_store&) = delete;
  session_store& operator=(const session_store&) = delete;

  const std::filesystem::path& dir() const { return dir_; }

  // session.json, readable by the server's user only (it holds tokens).
  result<bool> write_meta(const std::string& name, const std::string& editor_token,
                          const std::string& viewer_token);
  // snapshot.json at op number op_seq, then an empty journal.
  result<bool> write_snapshot(std::uint64_t op_seq, const std::optional<std::string>& level_file,
                              const level_doc& level);
  // Writes the record whole, or on failure cuts the journal back to where
  // it was, so that a later record never follows a partial one.
  result<bool> append(const journal_record& record);
  // The same for `records` records whose lines (journal_line) are `lines`,
  // with one write.
  result<bool> append_lines(std::string_view lines, std::size_t records);
  // Flushes appended records to the disk (they survive a killed process
  // as soon as append returns; this makes them survive a power cut).
  result<bool> sync();

  std::size_t records_since_snapshot() const { return records_; }
  std::uint64_t journal_bytes() const { return bytes_; }

 private:
  session_store(std::filesystem::path dir, int fd, std::uint64_t bytes);

  std::filesystem::path dir_;
  int fd_ = -1;
  std::uint64_t bytes_ = 0;
  std::size_t records_ = 0;
  bool dirty_ = false;
};

// The text of one journal record, newline included (also what a fleet's
// log holds, without the newline).
std::string journal_line(const journal_record& record);
// One journal line without its newline: the record, or why it is not one
// (no checksum, one that does not match, not a record).
result<journal_record> parse_journal_line(std::string_view line);

// snapshot.json's text: a header line {"op_seq","level_file"}, then the level.
std::string snapshot_text(std::uint64_t op_seq, const std::optional<std::string>& level_file,
                          const level_doc& level);
// Reads such a text into out's op_seq, level_file and level; errors name `source`.
result<bool> parse_snapshot_text(std::string_view text, const std::string& source, stored_session& out);

}  // namespace roomcast::level
