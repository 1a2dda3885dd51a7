#pragma once

#include <chrono>
#include <cstdint>
#include <functional>
#include <map>
#include <optional>
#include <string>
#include <string_view>
#include <variant>
#include <vector>

#include <boost/json/object.hpp>

#include "level/edit_ops.hpp"

namespace roomcast::level {

// What a session remembers of its edits: each participant's steps to undo
// and to redo, and who last changed each object. Undo applies the inverse of
// a participant's last edit as a new op; someone else's later change to the
// object wins, so such a step is refused. A run of updates of one object by
// one editor less than the merge window apart (a field being dragged, a value
// typed digit by digit) is one step to undo, and so are all the updates made
// under one edit lock (a drag), however far apart. A batch op is one step. No clock of its own: time comes
// from the function it is given, so tests can move it by hand.

using history_clock = std::chrono::steady_clock;

// One step a participant can undo (or redo).
struct history_step {
  std::uint64_t op_seq = 0;          // the op it takes back (of a merged run, the last one)
  boost::json::object op;            // the op that takes it back
  std::vector<std::string> targets;  // what it changed: ids, "sun" or "ambient" (a batch: several)
  bool mergeable = false;            // updates only, with nothing undone since: later updates may join it
  history_clock::time_point at{};
  std::uint64_t hold = 0;  // the edit lock hold it was made under (0: none)
};

// One participant's steps; it travels with the participant (kept while one
// whose connection dropped may resume).
struct undo_stacks {
  std::vector<history_step> undo, redo;
  void clear() {
    undo.clear();
    redo.clear();
  }
};

// Who made an op, as messages name them.
struct history_author {
  std::string id, name;
};

// Why an undo or redo was refused; nothing changed.
enum class undo_refusal { nothing_to_undo, conflict };
struct undo_refused {
  undo_refusal why = undo_refusal::nothing_to_undo;
  std::string message;  // "undo: nothing to undo", "m1 was moved by Bob (c2) since; undo refused"
};

class edit_history {
 public:
  using now_function = std::function<history_clock::time_point()>;
  static constexpr auto default_merge_window = std::chrono::milliseconds(1000);
  static constexpr std::size_t default_max_steps = 1000;  // older edits can no longer be undone

  explicit edit_history(now_function now = history_clock::now,
                        std::chrono::milliseconds merge_window = default_merge_window,
                        std::size_t max_steps = default_max_steps);

  // `by` made `a`, now op number op_seq: its inverse becomes a step to undo,
  // or joins the last one (which keeps the state before the run), and what
  // was undone stays undone (a new edit starts a new branch). `hold` names
  // the edit lock hold of `by` that covers everything `a` changed (0: none):
  // updates within one hold join one step whatever the time between them.
  // `merge` says whether it joins the last step, as would_merge() said where
  // the op was decided (a fleet replica follows the owner's word); by
  // default it is decided here and now.
  void edited(undo_stacks& mine, const history_author& by, const applied_edit& a, std::uint64_t op_seq,
              std::uint64_t hold = 0, std::optional<bool> merge = std::nullopt);
  // Whether `a`, made now by `by` under `hold`, would join the last step.
  bool would_merge(const undo_stacks& mine, const history_author& by, const applied_edit& a,
                   std::uint64_t hold) const {
    return merges(mine, by, a, now_(), hold);
  }
  // Takes the step an undo (or redo) would apply off its stack. A refused
  // step is dropped too, so the next undo reaches the edit before it. An
  // edit after an undo starts a new step.
  std::variant<history_step, undo_refused> take(undo_stacks& mine, const history_author& by, bool redo);
  // A step taken that could not be applied for now (an object of it is
  // locked) goes back on top of its stack.
  void put_back(undo_stacks& mine, bool redo, history_step step) {
    (redo ? mine.redo : mine.undo).push_back(std::move(step));
  }
  // The step taken was applied as `a`, op number op_seq: its inverse goes on
  // the other stack.
  void undone(undo_stacks& mine, const history_author& by, bool redo, const applied_edit& a,
              std::uint64_t op_seq);
  // An undo (or redo) that was decided elsewhere and applied as `a`, op
  // number op_seq: its step leaves the top of its stack (unchecked: the
  // deciding session checked it) and its inverse goes on the other.
  void undone_elsewhere(undo_stacks& mine, const history_author& by, bool redo, const applied_edit& a,
                        std::uint64_t op_seq);

  // Who last changed each object (and the sun and the ambient light), for a
  // newcomer's inspector: {"<target>": {"by","name","verb","ago_ms"}}.
  boost::json::object changes_json() const;
  // A new level: its ids may mean other objects, so nobody's change counts.
  void forget_changes() { changes_.clear(); }

 private:
  // The last change a participant made to an object.
  struct change {
    std::uint64_t op_seq = 0;
    std::string by, name, verb;
    history_clock::time_point at{};
  };

  bool merges(const undo_stacks& mine, const history_author& by, const applied_edit& a,
              history_clock::time_point now, std::uint64_t hold) const;
  std::optional<std::string> conflict(const history_author& by, const history_step& s, bool redo) const;
  void record_change(const history_author& by, const applied_edit& a, std::uint64_t op_seq,
                     history_clock::time_point now);
  std::optional<std::string> conflict_on(const history_author& by, const std::string& target,
                                         std::uint64_t since, bool redo) const;

  now_function now_;
  std::chrono::milliseconds merge_window_;
  std::size_t max_steps_;
  std::map<std::string, std::vector<change>, std::less<>> changes_;
};

}  // namespace roomcast::level
