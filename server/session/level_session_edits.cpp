// The edit pipeline of a level_session: an edit message is looked up in the
// op table, applied to the level, its scene built, committed to the op log,
// numbered and announced, and the edit history told (see level_session.hpp).
#include "server/session/level_session.hpp"

#include <spdlog/spdlog.h>
#include <boost/asio/post.hpp>
#include <boost/json/serialize.hpp>

#include "level/op_table.hpp"
#include "level/scene_builder.hpp"
#include "level/scene_update.hpp"
#include "server/session/messages.hpp"

namespace roomcast::server {
namespace {

namespace json = boost::json;
namespace asio = boost::asio;

std::vector<std::string> targets_of(const level::applied_edit& a) {
  std::vector<std::string> out;
  for (const level::edit_change& c : a.changes) out.push_back(c.target);
  return out;
}

// A lock or unlock request as it goes to the owner: its "ids", if any.
json::object lock_request(const std::vector<std::string>* ids) {
  json::object request;
  if (ids) {
    json::array& list = request["ids"].emplace_array();
    for (const std::string& id : *ids) list.push_back(json::value(id));
  }
  return request;
}

error_kind to_kind(level::edit_error e) {
  switch (e) {
    case level::edit_error::not_found:
      return error_kind::not_found;
    case level::edit_error::asset_error:
      return error_kind::asset_error;
    case level::edit_error::invalid_argument:
      break;
  }
  return error_kind::invalid_argument;
}

}  // namespace

void level_session::edit(std::string client_id, json::object op, std::optional<std::uint32_t> re) {
  asio::post(strand_, [self = shared_from_this(), client_id = std::move(client_id), op = std::move(op), re] {
    participant* p = self->participants_.find(client_id);
    if (!p || self->stopped_) return;
    if (const std::string& off = self->log_->read_only(); !off.empty())
      return self->reply_error(*p, error_kind::read_only, off, re);
    // A retry of an edit sent before a reconnect is not applied twice.
    if (re) {
      if (p->last_edit_seq && *re <= *p->last_edit_seq)
        return self->reply_error(*p, error_kind::duplicate,
                                 "edit seq " + std::to_string(*re) + " was already handled", re);
      p->last_edit_seq = *re;
    }
    if (!self->log_->decides_here()) return self->forward(*p, std::move(op), re, "");
    self->dispatch_edit(*p, op, re);
  });
}

// The op table says who carries an op out; an unknown op goes to
// apply_edit too, which names it in its refusal.
void level_session::dispatch_edit(participant& p, const json::object& op, std::optional<std::uint32_t> re) {
  const level::op_spec* spec = level::op_of(op);
  switch (spec ? spec->handling : level::op_handling::document) {
    case level::op_handling::undo:
      return do_undo(p, false, re);
    case level::op_handling::redo:
      return do_undo(p, true, re);
    case level::op_handling::load_level:
      return do_load_level(p, op, re);
    case level::op_handling::save_level:
      return do_save_level(p, op, re);
    case level::op_handling::restore:
      return do_restore(p, op, re);
    case level::op_handling::document:
      break;
  }
  do_edit(p, op, re);
}

void level_session::do_edit(participant& p, const json::object& op, std::optional<std::uint32_t> re) {
  // A copy of the counters: an edit refused for a lock uses up no id.
  level::id_counters ids = ids_;
  level::edit_result r = level::apply_edit(level_, op, ids, {assets_, assets_.root()});
  if (auto* f = std::get_if<level::edit_failure>(&r)) return reply_error(p, to_kind(f->code), f->message, re);
  auto& a = std::get<level::applied_edit>(r);
  if (auto held = lock_refusal(p, a)) return reply_error(p, error_kind::locked, *held, re);
  ids_ = std::move(ids);
  commit_edit(p, a, re);
}

// p's edit `a` committed as a step of p's history: a step of its own, or
// part of p's last one. The record says which, so that a fleet's replicas
// keep everyone's steps as the owner does (and one that becomes the owner
// can undo them).
void level_session::commit_edit(participant& p, level::applied_edit& a, std::optional<std::uint32_t> re) {
  const std::uint64_t hold = lock_hold(p, a);
  const bool merge = history_.would_merge(p.steps, author(p), a, hold);
  if (const auto seq = commit(p, a, re, merge ? "merge" : "edit"))
    history_.edited(p.steps, author(p), a, *seq, hold, merge);
}

// Undo applies the inverse of the participant's last edit as a new op, so
// everyone sees it in order like any other; redo applies the inverse of that.
void level_session::do_undo(participant& p, bool redo, std::optional<std::uint32_t> re) {
  auto taken = history_.take(p.steps, author(p), redo);
  if (auto* no = std::get_if<level::undo_refused>(&taken)) {
    const bool conflict = no->why == level::undo_refusal::conflict;
    return reply_error(p, conflict ? error_kind::conflict : error_kind::invalid_argument, no->message, re);
  }
  auto& step = std::get<level::history_step>(taken);
  const std::string what = redo ? "redo" : "undo";
  level::id_counters ids = ids_;
  level::edit_result r = level::apply_edit(level_, step.op, ids, {assets_, assets_.root()}, true);
  if (auto* f = std::get_if<level::edit_failure>(&r))
    return reply_error(p, to_kind(f->code), what + " refused: " + f->message, re);
  auto& a = std::get<level::applied_edit>(r);
  // A lock passes: the step stays, to be undone once it is released.
  if (auto held = lock_refusal(p, a)) {
    history_.put_back(p.steps, redo, std::move(step));
    return reply_error(p, error_kind::locked, what + " refused: " + *held, re);
  }
  ids_ = std::move(ids);
  if (const auto seq = commit(p, a, re, what)) history_.undone(p.steps, author(p), redo, a, *seq);
}

// Why `a` may not be made by `p`: an object of it someone else holds.
std::optional<std::string> level_session::lock_refusal(const participant& p,
                                                       const level::applied_edit& a) const {
  return held_by_other(p.id, targets_of(a));
}

std::optional<std::string> level_session::held_by_other(const std::string& by,
                                                        const std::vector<std::string>& objects) const {
  if (auto held = edit_locks::refusal(participants_.list(), by, objects)) return held;
  for (const auto& [id, r] : remote_)
    if (auto held = edit_locks::refusal(r.who, by, objects)) return held;
  return std::nullopt;
}

// The lock hold of p's that `a` was made under (its locks renewed), or 0.
std::uint64_t level_session::lock_hold(participant& p, const level::applied_edit& a) {
  return locks_.edited(p, targets_of(a));
}

void level_session::lock(std::string client_id, std::vector<std::string> ids,
                         std::optional<std::uint32_t> re) {
  asio::post(strand_,
             [self = shared_from_this(), client_id = std::move(client_id), ids = std::move(ids), re] {
               participant* p = self->participants_.find(client_id);
               if (!p || self->stopped_) return;
               // Fleet mode: the owner decides for everyone.
               if (!self->log_->decides_here()) return self->forward(*p, lock_request(&ids), re, "lock");
               self->take_lock(*p, ids, re);
             });
}

void level_session::take_lock(participant& p, const std::vector<std::string>& ids,
                              std::optional<std::uint32_t> re) {
  for (const std::string& id : ids)
    if (!has_object(id))
      return reply_error(p, error_kind::not_found, "lock.ids: no object \"" + id + "\"", re);
  if (auto held = held_by_other(p.id, ids)) return reply_error(p, error_kind::locked, *held, re);
  locks_.lock(p, ids);
  schedule_presence();
  schedule_lock_expiry();
}

void level_session::unlock(std::string client_id, std::optional<std::vector<std::string>> ids) {
  asio::post(strand_, [self = shared_from_this(), client_id = std::move(client_id), ids = std::move(ids)] {
    participant* p = self->participants_.find(client_id);
    if (p && !self->stopped_ && !self->log_->decides_here())
      return self->forward(*p, lock_request(ids ? &*ids : nullptr), std::nullopt, "unlock");
    if (p && edit_locks::unlock(*p, ids ? &*ids : nullptr)) self->schedule_presence();
  });
}

// One timer for all locks, at the earliest a lock could fall idle; locks
// renewed since are found alive then and the timer set again.
void level_session::schedule_lock_expiry() {
  if (lock_timer_armed_ || stopped_) return;
  auto next = locks_.next_expiry(participants_.list());
  for (const auto& [id, r] : remote_)
    if (auto t = locks_.next_expiry(r.who); t && (!next || *t < *next)) next = t;
  if (!next) return;
  lock_timer_armed_ = true;
  lock_timer_.expires_at(*next);
  lock_timer_.async_wait([self = shared_from_this()](boost::system::error_code ec) {
    self->lock_timer_armed_ = false;
    if (ec || self->stopped_) return;
    bool expired = self->locks_.expire(self->participants_.list());
    for (auto& [id, r] : self->remote_) expired = self->locks_.expire(r.who) || expired;
    if (expired) self->schedule_presence();
    self->schedule_lock_expiry();
  });
}

// Makes `a`, made by p, the session's state (apply_and_publish), checked
// against the level's limits and committed to the op log. Returns the op's
// number, or nothing when it was refused (then nothing changed, and the
// sender was told). `a.level` is moved away.
std::optional<std::uint64_t> level_session::commit(participant& p, level::applied_edit& a,
                                                   std::optional<std::uint32_t> re, const std::string& step) {
  const auto refused =
      apply_and_publish(a, p.id, re, [&](const render::scene& built) -> std::optional<op_refusal> {
        auto over = level::over_level_triangles(built, max_level_triangles_);
        if (!over) over = level::over_level_textures(built);
        if (over)
          return op_refusal{error_kind::too_large,
                            std::string(level::op_name(a.op).value_or("edit")) + ": " + *over};
        level::journal_record record{op_seq_ + 1, p.id, a.op, re, p.name, now_ms(), step};
        return log_->append(std::move(record));
      });
  if (!refused) return op_seq_;
  reply_error(p, refused->kind, refused->message, re);
  return std::nullopt;
}

// The one road of an op that changes the document, the owner's and a fleet
// replica's alike: its scene is built (meshes come from the asset store's
// cache), `commit` may refuse it, then it becomes op op_seq_ + 1, everyone
// is told, and the op log snapshots when one is due. On a refusal nothing
// changed. `a.level` is moved away.
std::optional<op_refusal> level_session::apply_and_publish(level::applied_edit& a, const std::string& by,
                                                           std::optional<std::uint32_t> re,
                                                           const commit_step& commit) {
  auto built = level::update_scene(level_, scene_.current()->scene, a.level, assets_);
  if (!built) return op_refusal{error_kind::asset_error, built.message()};
  log_warnings(built->warnings);
  if (auto refused = commit(built->scene)) return refused;
  make_current(a, std::move(built->scene), by, re);
  log_->after_op(op_seq_, level_, level_file_);
  return std::nullopt;
}

// The level after `a` (moved away) with its scene becomes the session's, as
// op op_seq_ + 1 made by `by`, and everyone is told.
void level_session::make_current(level::applied_edit& a, render::scene scene, const std::string& by,
                                 std::optional<std::uint32_t> re) {
  level::level_doc before = std::move(level_);
  level_ = std::move(a.level);
  ++op_seq_;
  // A removed object is nobody's selection and nobody's lock any more (both
  // are let go, whichever held it).
  bool deselected = false;
  for (const level::edit_change& c : a.changes) {
    if (c.verb != "removed") continue;
    const bool unselected = participants_.deselect(c.target);
    bool unlocked = edit_locks::release(participants_.list(), c.target);
    const std::vector<std::string> gone{c.target};
    for (auto& [id, r] : remote_) unlocked = edit_locks::unlock(r.who, &gone) || unlocked;
    deselected = deselected || unselected || unlocked;
  }
  if (deselected) schedule_presence();
  if (level_.name != before.name) update_summary();  // set_level renamed it: the listings say so
  install_scene(std::move(scene), before);
  note_op(by, a.op);
  broadcast_applied(by, a.op, re);
}

// Commits op number op_seq_ + 1 to the op log; false (the sender told)
// when it is refused.
bool level_session::journal(const participant& p, const json::object& op, std::optional<std::uint32_t> re) {
  auto refused = log_->append({op_seq_ + 1, p.id, op, re, p.name, now_ms(), ""});
  if (refused) reply_error(p, refused->kind, refused->message, re);
  return !refused;
}

void level_session::forward(const participant& p, json::object request, std::optional<std::uint32_t> re,
                            const std::string& kind) {
  if (auto refused = log_->forward(p, std::move(request), re, kind))
    reply_error(p, refused->kind, refused->message, re);
}

void level_session::broadcast_applied(const std::string& by, json::object op,
                                      std::optional<std::uint32_t> re) {
  json::object out;
  out["type"] = "applied";
  out["op_seq"] = op_seq_;
  out["by"] = by;
  set_re(out, re);
  out["op"] = std::move(op);
  // Everyone's marker of changes not in the level file (an undo back to it clears it).
  out["unsaved"] = level_ != saved_;
  // To everyone here now (who joins later has it in its welcome), once the
  // disk holds the op.
  held_messages::message m{op_seq_, {}, {}, re, std::make_shared<const std::string>(json::serialize(out))};
  participants_.for_each_client([&](const participant& q, session_client&) {
    m.to.push_back(q.client);
    if (q.id == by) m.sender = q.client;
  });
  held_->hold(std::move(m));
}

// The flusher's refusal, on the strand (or at stop, with what the disk held):
// editing turns off, and no op after `durable` is announced; each one's
// sender is told instead.
void level_session::on_flushed(std::uint64_t durable, const std::string& error) {
  if (persistence_.stored()) persistence_.flushed(durable, error);
  if (error.empty()) return held_->release(durable);
  held_->refuse_after(durable, [&](std::uint64_t op_seq, std::optional<std::uint32_t> re) {
    return error_message(
        error_kind::read_only,
        "op " + std::to_string(op_seq) + " cannot be saved, so it is not announced: " + log_->read_only(),
        re);
  });
}

}  // namespace roomcast::server
