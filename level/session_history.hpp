#pragma once

#include <cstdint>
#include <deque>
#include <optional>
#include <string>
#include <variant>
#include <vector>

#include <boost/json/object.hpp>

#include "level/edit_ops.hpp"
#include "level/level.hpp"

namespace roomcast::level {

// A session's history (docs/protocol.md "History"): every op it numbered,
// newest last, with who made it, when and what it was, and the level as it
// stood at the base, the op number from which the ops after it can be
// replayed to find the level right after any of them. The base moves up to
// the newest op when the ops since it reach `max_restorable` (the journal's
// --snapshot-every, so that the window is the one the journal holds before
// its snapshot), at a load_level and at a restart (the snapshot the journal
// starts from); entries before it stay listed, without their op, but cannot
// be restored to. At most `max_listed` entries are kept (the oldest go).
// Pure: the session gives the time and calls it from its strand.
struct history_entry {
  std::uint64_t op_seq = 0;
  std::string by;          // the client id that made it
  std::string name;        // their name then; empty when not known
  std::int64_t at_ms = 0;  // milliseconds since 1970 (UTC); 0 when not known
  std::string what;        // one line for people: "add_model m3 \"Crate\"", "batch of 3: ..."
  boost::json::object op;  // the op as applied, kept while the entry can be restored to
};

inline constexpr std::size_t max_history_page = 100;

struct history_page {
  std::vector<const history_entry*> entries;  // newest first
  bool more = false;                          // older entries than the last of these are held
  std::uint64_t restorable_from = 0;          // the base: entries at or after it can be restored to
};

enum class history_refusal { not_found, compacted, failed };

struct history_failure {
  history_refusal why = history_refusal::not_found;
  std::string message;
};

class session_history {
 public:
  explicit session_history(std::size_t max_listed = 10000, std::size_t max_restorable = 1000)
      : max_listed_(max_listed), max_restorable_(max_restorable) {}

  void set_max_restorable(std::size_t n) { max_restorable_ = n < 1 ? 1 : n; }
  // `level` is the level right after op `op_seq`: entries up to it can no
  // longer be replayed (their ops are let go), op_seq itself can be restored to.
  void rebase(std::uint64_t op_seq, const level_doc& level);
  // Op e.op_seq (the next one), which left the level as `after`.
  void record(history_entry e, const level_doc& after);
  // An op read back from the journal at a restart, after the base: as
  // record(), without moving the base.
  void seed(history_entry e);

  // Up to `limit` (1..max_history_page) entries older than `before` (none:
  // from the newest), newest first.
  history_page page(std::optional<std::uint64_t> before, std::size_t limit) const;
  std::uint64_t base() const { return base_seq_; }
  const history_entry* find(std::uint64_t op_seq) const;

  // The level right after op `op_seq`: the base with the ops after it
  // replayed (at most max_restorable of them), with a copy of the session's
  // id counters.
  std::variant<level_doc, history_failure> level_at(std::uint64_t op_seq, id_counters ids,
                                                    const edit_context& ctx) const;

 private:
  std::size_t max_listed_, max_restorable_;
  std::deque<history_entry> entries_;
  std::uint64_t base_seq_ = 0;
  level_doc base_;
  std::size_t since_base_ = 0;
};

// One line saying what an op did, at most about 160 bytes.
std::string describe_op(const boost::json::object& op);

}  // namespace roomcast::level
