// The history of a level_session (docs/protocol.md "History"): every op
// with who made it and when, paged to whoever asks, and restore, which
// brings the level back to its state right after one of them as one new
// batch (see level/session_history.hpp for how far back it can go).
#include <algorithm>
#include <chrono>

#include <boost/asio/post.hpp>
#include <boost/json/serialize.hpp>

#include "level/restore_ops.hpp"
#include "server/session/level_session.hpp"
#include "server/session/messages.hpp"

namespace roomcast::server {
namespace {

namespace json = boost::json;
namespace asio = boost::asio;

// More than this many changes in one restore is refused (too_large): its
// applied message would not fit a client's message limit.
constexpr std::size_t max_restore_ops = 5000;

json::object entry_json(const level::history_entry& e, std::uint64_t restorable_from) {
  json::object o;
  o["op_seq"] = e.op_seq;
  o["by"] = e.by;
  o["name"] = e.name;
  if (e.at_ms > 0)
    o["at"] = e.at_ms;
  else
    o["at"] = nullptr;
  o["what"] = e.what;
  o["restorable"] = e.op_seq >= restorable_from;
  return o;
}

error_kind to_kind(level::history_refusal r) {
  switch (r) {
    case level::history_refusal::compacted:
      return error_kind::compacted;
    case level::history_refusal::failed:
      return error_kind::conflict;
    case level::history_refusal::not_found:
      break;
  }
  return error_kind::not_found;
}

}  // namespace

std::int64_t level_session::now_ms() {
  return std::chrono::duration_cast<std::chrono::milliseconds>(
             std::chrono::system_clock::now().time_since_epoch())
      .count();
}

std::string level_session::name_of(const std::string& client_id) const {
  for (const participant& p : participants_.list())
    if (p.id == client_id) return p.name;
  if (const auto it = remote_.find(client_id); it != remote_.end()) return it->second.who.name;
  return {};
}

void level_session::note_op(const std::string& by, const json::object& op) {
  op_history_.record({op_seq_, by, name_of(by), now_ms(), level::describe_op(op), op}, level_);
}

// The snapshot the journal starts from is the base; its records, as far as
// they were replayed, are the entries after it.
void level_session::seed_history(persistence& p) {
  op_history_.set_max_restorable(p.snapshot_every);
  if (!p.history_base) return op_history_.rebase(op_seq_, level_);
  std::uint64_t base = op_seq_;
  for (const auto& r : p.history_records)
    if (r.op_seq <= op_seq_) base = std::min(base, r.op_seq - 1);
  op_history_.rebase(base, *p.history_base);
  for (auto& r : p.history_records) {
    if (r.op_seq > op_seq_) break;
    op_history_.seed({r.op_seq, r.by, r.name, r.at_ms, level::describe_op(r.op), std::move(r.op)});
  }
}

void level_session::history(std::string client_id, std::optional<std::uint64_t> before, std::size_t limit,
                            std::optional<std::uint32_t> re) {
  asio::post(strand_, [self = shared_from_this(), client_id = std::move(client_id), before, limit, re] {
    participant* p = self->participants_.find(client_id);
    if (!p || self->stopped_) return;
    const level::history_page page = self->op_history_.page(before, limit);
    json::object out;
    out["type"] = "history";
    set_re(out, re);
    out["op_seq"] = self->op_seq_;
    out["restorable_from"] = page.restorable_from;
    json::array& entries = out["entries"].emplace_array();
    for (const level::history_entry* e : page.entries)
      entries.push_back(entry_json(*e, page.restorable_from));
    out["more"] = page.more;
    if (auto c = p->client.lock())
      c->deliver_text(std::make_shared<const std::string>(json::serialize(out)), false);
  });
}

// The level right after op `to`, replayed from the history's base, against
// the level now: the difference is one trusted batch, applied, journalled,
// broadcast and undone as any edit of p's.
void level_session::do_restore(participant& p, const json::object& op, std::optional<std::uint32_t> re) {
  const json::value* to = op.if_contains("to");
  json::error_code ec;
  const std::uint64_t n = to && to->is_number() ? to->to_number<std::uint64_t>(ec) : 0;
  if (!to || !to->is_number() || ec)
    return reply_error(p, error_kind::invalid_argument, "restore.to: must be an op number of the history",
                       re);
  auto target = op_history_.level_at(n, ids_, {assets_, assets_.root()});
  if (auto* f = std::get_if<level::history_failure>(&target))
    return reply_error(p, to_kind(f->why), "restore refused: " + f->message, re);
  json::array ops = level::restore_ops(level_, std::get<level::level_doc>(target));
  const std::string label = "restore to op " + std::to_string(n);
  if (ops.empty())
    return reply_error(p, error_kind::invalid_argument, label + ": the level is already as it was then", re);
  if (ops.size() > max_restore_ops)
    return reply_error(p, error_kind::too_large,
                       label + ": " + std::to_string(ops.size()) + " changes, more than " +
                           std::to_string(max_restore_ops) + "; restore to a later op",
                       re);
  level::id_counters ids = ids_;
  level::edit_result r = level::apply_edit(level_, json::object{{"op", "batch"}, {"ops", std::move(ops)}},
                                           ids, {assets_, assets_.root()}, true);
  if (auto* f = std::get_if<level::edit_failure>(&r))
    return reply_error(p, error_kind::conflict, label + " refused: " + f->message, re);
  auto& a = std::get<level::applied_edit>(r);
  a.op["restore_to"] = n;
  a.updates_only = false;  // its own undo step, never merged with an edit before it
  if (auto held = lock_refusal(p, a))
    return reply_error(p, error_kind::locked, label + " refused: " + *held, re);
  ids_ = std::move(ids);
  commit_edit(p, a, re);
}

}  // namespace roomcast::server
