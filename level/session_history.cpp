#include "level/session_history.hpp"

#include <algorithm>

#include <boost/json/serialize.hpp>

#include "level/op_table.hpp"

namespace roomcast::level {
namespace {

namespace json = boost::json;

constexpr std::size_t max_what_bytes = 160;

std::string string_of(const json::object& o, std::string_view key) {
  const json::value* v = o.if_contains(key);
  return v && v->is_string() ? std::string(v->as_string()) : std::string();
}

// "add_model m3 \"Crate\"": the op, its object and the name it has.
std::string describe_one(const json::object& op) {
  std::string out(op_name(op).value_or("?"));
  if (const std::string id = string_of(op, "id"); !id.empty()) out += " " + id;
  if (const std::string name = string_of(op, "name"); !name.empty()) out += " \"" + name + "\"";
  if (out == "save_level" || out == "load_level")
    if (const std::string level = string_of(op, "level"); !level.empty()) out += " " + level;
  return out;
}

}  // namespace

std::string describe_op(const json::object& op) {
  std::string out;
  const json::value* members = op.if_contains("ops");
  if (op_name(op) == "batch" && members && members->is_array()) {
    const json::array& list = members->as_array();
    if (const json::value* to = op.if_contains("restore_to"); to && to->is_number())
      out = "restore to op " + json::serialize(*to) + " (" + std::to_string(list.size()) +
            (list.size() == 1 ? " change)" : " changes)");
    else {
      out = "batch of " + std::to_string(list.size()) + ":";
      for (std::size_t i = 0; i < list.size() && out.size() < max_what_bytes; ++i)
        out += (i ? ", " : " ") + (list[i].is_object() ? describe_one(list[i].as_object()) : "?");
    }
  } else {
    out = describe_one(op);
  }
  if (out.size() > max_what_bytes) {
    std::size_t cut = max_what_bytes;
    while (cut > 0 && (static_cast<unsigned char>(out[cut]) & 0xC0) == 0x80) --cut;  // whole UTF-8 characters
    out.resize(cut);
    out += "...";
  }
  return out;
}

void session_history::rebase(std::uint64_t op_seq, const level_doc& level) {
  base_seq_ = op_seq;
  base_ = level;
  since_base_ = 0;
  for (history_entry& e : entries_)
    if (e.op_seq <= op_seq) e.op = {};
}

void session_history::record(history_entry e, const level_doc& after) {
  entries_.push_back(std::move(e));
  while (entries_.size() > max_listed_) entries_.pop_front();
  if (++since_base_ >= max_restorable_) rebase(entries_.back().op_seq, after);
}

void session_history::seed(history_entry e) {
  entries_.push_back(std::move(e));
  while (entries_.size() > max_listed_) entries_.pop_front();
  ++since_base_;
}

history_page session_history::page(std::optional<std::uint64_t> before, std::size_t limit) const {
  history_page out;
  out.restorable_from = base_seq_;
  limit = std::clamp<std::size_t>(limit, 1, max_history_page);
  auto it = entries_.rbegin();
  if (before)
    while (it != entries_.rend() && it->op_seq >= *before) ++it;
  for (; it != entries_.rend() && out.entries.size() < limit; ++it) out.entries.push_back(&*it);
  out.more = it != entries_.rend();
  return out;
}

const history_entry* session_history::find(std::uint64_t op_seq) const {
  const auto it = std::lower_bound(entries_.begin(), entries_.end(), op_seq,
                                   [](const history_entry& e, std::uint64_t n) { return e.op_seq < n; });
  return it != entries_.end() && it->op_seq == op_seq ? &*it : nullptr;
}

std::variant<level_doc, history_failure> session_history::level_at(std::uint64_t op_seq, id_counters ids,
                                                                   const edit_context& ctx) const {
  const std::string op = "op " + std::to_string(op_seq);
  if (op_seq < base_seq_)
    return history_failure{history_refusal::compacted,
                           op + " is before op " + std::to_string(base_seq_) +
                               ", where the journal was compacted into a snapshot (or a level was loaded, "
                               "or the server restarted); the level as it was then is not kept"};
  const bool newest = entries_.empty() ? op_seq == base_seq_ : op_seq <= entries_.back().op_seq;
  if (!newest) return history_failure{history_refusal::not_found, "no " + op + " in the history"};
  level_doc level = base_;
  for (auto it = std::upper_bound(entries_.begin(), entries_.end(), base_seq_,
                                  [](std::uint64_t n, const history_entry&e) { return n < e.op_seq; });
       it != entries_.end() && it->op_seq <= op_seq; ++it) {
    const auto name = op_name(it->op);
    if (name == "save_level") {
      if (const std::string n = string_of(it->op, "name"); !n.empty()) level.name = n;
      continue;
    }
    edit_result r = apply_edit(level, it->op, ids, ctx, true);
    if (auto* f = std::get_if<edit_failure>(&r))
      return history_failure{history_refusal::failed,
                             "op " + std::to_string(it->op_seq) + " no longer applies: " + f->message};
    level = std::move(std::get<applied_edit>(r).level);
  }
  return level;
}

}  // namespace roomcast::level
