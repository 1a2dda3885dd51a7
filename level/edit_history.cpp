#include "level/edit_history.hpp"

#include <algorithm>

namespace roomcast::level {
namespace {

namespace json = boost::json;

std::vector<std::string> targets_of(const applied_edit& a) {
  std::vector<std::string> out;
  for (const edit_change& c : a.changes)
    if (std::find(out.begin(), out.end(), c.target) == out.end()) out.push_back(c.target);
  return out;
}

bool has(const std::vector<std::string>& list, const std::string& t) {
  return std::find(list.begin(), list.end(), t) != list.end();
}

// The same objects, in any order (targets_of lists each once).
bool same_objects(const std::vector<std::string>& a, const std::vector<std::string>& b) {
  return a.size() == b.size() &&
         std::all_of(a.begin(), a.end(), [&](const std::string& t) { return has(b, t); });
}

// The ops of `op`: a batch's members, or itself.
json::array members_of(const json::object& op) {
  if (const json::value* ops = op.if_contains("ops"); ops && op.at("op") == "batch") return ops->as_array();
  return json::array{op};
}

// `a`, an update joining `step` under a hold, may change objects the step
// did not: their part of a's inverse (the state the hold found them in, as
// nobody else could change them since) joins the step's inverse. A batch's
// inverse lists its members' inverses last member first.
void extend(history_step& step, const applied_edit& a) {
  const bool all_known = std::all_of(a.changes.begin(), a.changes.end(),
                                     [&](const edit_change& c) { return has(step.targets, c.target); });
  if (all_known) return;
  json::array inverses = members_of(a.inverse);
  json::array ops = members_of(step.op);
  const std::size_t n = a.changes.size();
  for (std::size_t k = 0; k < inverses.size() && k < n; ++k)
    if (!has(step.targets, a.changes[n - 1 - k].target)) ops.push_back(std::move(inverses[k]));
  for (const edit_change& c : a.changes)
    if (!has(step.targets, c.target)) step.targets.push_back(c.target);
  step.op = json::object{{"op", "batch"}, {"ops", std::move(ops)}};
}

std::string describe(const std::string& target) {
  if (target == "sun") return "the sun";
  if (target == "ambient") return "the ambient light";
  return target;
}

}  // namespace

edit_history::edit_history(now_function now, std::chrono::milliseconds merge_window, std::size_t max_steps)
    : now_(std::move(now)), merge_window_(merge_window), max_steps_(std::max<std::size_t>(1, max_steps)) {}

void edit_history::edited(undo_stacks& mine, const history_author& by, const applied_edit& a,
                          std::uint64_t op_seq, std::uint64_t hold, std::optional<bool> decided) {
  const auto now = now_();
  const bool merge = decided ? *decided && !mine.undo.empty() : merges(mine, by, a, now, hold);
  record_change(by, a, op_seq, now);
  mine.redo.clear();
  if (merge) {
    history_step& top = mine.undo.back();
    if (hold != 0) extend(top, a);
    top.op_seq = op_seq;
    top.at = now;
    return;
  }
  mine.undo.push_back(history_step{op_seq, a.inverse, targets_of(a), a.updates_only, now, hold});
  if (mine.undo.size() > max_steps_) mine.undo.erase(mine.undo.begin());
}

// The top step's inverse restores what an update of the objects it changed
// changes: then the update can join it (and under a hold, any update of the
// hold's objects can, see extend()).
bool edit_history::merges(const undo_stacks& mine, const history_author& by, const applied_edit& a,
                          history_clock::time_point now, std::uint64_t hold) const {
  if (!a.updates_only || mine.undo.empty()) return false;
  const history_step& top = mine.undo.back();
  // A step made under a hold takes the edits of that hold only, and all of them.
  if (top.hold != hold) return false;
  const bool joins = hold != 0 || (same_objects(top.targets, targets_of(a)) && now - top.at < merge_window_);
  return top.mergeable && joins && !conflict(by, top, false);
}

std::variant<history_step, undo_refused> edit_history::take(undo_stacks& mine, const history_author& by,
                                                            bool redo) {
  auto& from = redo ? mine.redo : mine.undo;
  const std::string what = redo ? "redo" : "undo";
  if (from.empty()) return undo_refused{undo_refusal::nothing_to_undo, what + ": nothing to " + what};
  history_step step = std::move(from.back());
  from.pop_back();
  if (!mine.undo.empty()) mine.undo.back().mergeable = false;
  if (auto message = conflict(by, step, redo))
    return undo_refused{undo_refusal::conflict, std::move(*message)};
  return step;
}

void edit_history::undone(undo_stacks& mine, const history_author& by, bool redo, const applied_edit& a,
                          std::uint64_t op_seq) {
  record_change(by, a, op_seq, now_());
  (redo ? mine.undo : mine.redo).push_back(history_step{op_seq, a.inverse, targets_of(a)});
}

void edit_history::undone_elsewhere(undo_stacks& mine, const history_author& by, bool redo,
                                    const applied_edit& a, std::uint64_t op_seq) {
  auto& from = redo ? mine.redo : mine.undo;
  if (!from.empty()) from.pop_back();
  if (!mine.undo.empty()) mine.undo.back().mergeable = false;
  undone(mine, by, redo, a, op_seq);
}

// Anyone else's change to any object of the step after it wins.
std::optional<std::string> edit_history::conflict(const history_author& by, const history_step& s,
                                                  bool redo) const {
  for (const std::string& target : s.targets)
    if (auto message = conflict_on(by, target, s.op_seq, redo)) return message;
  return std::nullopt;
}

// The latest change by someone else to `target` after op `since`, named.
std::optional<std::string> edit_history::conflict_on(const history_author& by, const std::string& target,
                                                     std::uint64_t since, bool redo) const {
  const auto it = changes_.find(target);
  if (it == changes_.end()) return std::nullopt;
  const change* last = nullptr;
  for (const change& c : it->second)
    if (c.by != by.id && c.op_seq > since && (!last || c.op_seq > last->op_seq)) last = &c;
  if (!last) return std::nullopt;
  return describe(target) + " was " + last->verb + " by " + last->name + " (" + last->by + ") since; " +
         (redo ? "redo" : "undo") + " refused";
}

void edit_history::record_change(const history_author& by, const applied_edit& a, std::uint64_t op_seq,
                                 history_clock::time_point now) {
  for (const edit_change& made : a.changes) {
    auto& changes = changes_[made.target];
    const auto mine =
        std::find_if(changes.begin(), changes.end(), [&](const change& c) { return c.by == by.id; });
    if (mine != changes.end()) changes.erase(mine);
    changes.push_back(change{op_seq, by.id, by.name, made.verb, now});
  }
}

json::object edit_history::changes_json() const {
  json::object out;
  const auto now = now_();
  for (const auto& [target, list] : changes_) {
    const change* last = nullptr;
    for (const change& c : list)
      if (!last || c.op_seq > last->op_seq) last = &c;
    if (!last) continue;
    const auto ago = std::chrono::duration_cast<std::chrono::milliseconds>(now - last->at).count();
    out[target] = json::object{{"by", last->by}, {"name", last->name}, {"verb", last->verb}, {"ago_ms", ago}};
  }
  return out;
}

}  // namespace roomcast::level
