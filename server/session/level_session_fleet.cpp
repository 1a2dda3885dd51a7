// Fleet mode of a level_session (docs/scale-out.md): the owner commits to
// the op log in Redis (fleet_op_log) and applies edits other nodes send to
// its inbox; a replica follows the log, applying each op as the owner did,
// and sends its clients' edits to the inbox.
#include "server/session/level_session.hpp"

#include <algorithm>

#include <spdlog/spdlog.h>
#include <boost/asio/post.hpp>
#include <boost/json/serialize.hpp>

#include "level/level_files.hpp"
#include "level/level_writer.hpp"
#include "level/op_table.hpp"
#include "level/scene_builder.hpp"
#include "level/session_store.hpp"
#include "server/session/messages.hpp"

namespace roomcast::server {
namespace {

namespace json = boost::json;
namespace asio = boost::asio;

}  // namespace

void level_session::join_fleet(fleet_settings settings, std::uint64_t op_seq, std::int64_t clock_ms) {
  // Sprites walk by the session's clock, the same on every node: as far as
  // they have come since the session was made.
  const auto now_ms = std::chrono::duration_cast<std::chrono::milliseconds>(
                          std::chrono::system_clock::now().time_since_epoch())
                          .count();
  if (now_ms > clock_ms)
    for (sprite_track& t : tracks_) advance(t, double(now_ms - clock_ms) / 1000.0);
  std::weak_ptr<level_session> weak = shared_from_this();
  // Each handler runs on the link's thread: it posts to the strand, and
  // never holds the session there (which would end it on that thread).
  const auto on_strand = [weak, strand = strand_](auto f) {
    return [weak, strand, f](auto... args) {
      asio::post(strand, [weak, f, args...]() mutable {
        if (auto self = weak.lock()) f(*self, std::move(args)...);
      });
    };
  };
  fleet_link::handlers h;
  h.on_owner = on_strand([](level_session& s, fleet::lease l, std::uint64_t seq, json::object locks) {
    s.become_owner(l, seq, locks);
  });
  h.on_demoted = on_strand([](level_session& s) { s.lose_ownership("the lease lapsed"); });
  h.on_records = on_strand([](level_session& s, std::vector<level::journal_record> records) {
    for (const auto& r : records) s.apply_logged(r);
  });
  h.on_inbox =
      on_strand([](level_session& s, std::vector<fleet::inbox_entry> in) { s.on_inbox(std::move(in)); });
  h.on_outbox =
      on_strand([](level_session& s, std::vector<fleet::outbox_entry> out) { s.on_outbox(std::move(out)); });
  h.on_presence = on_strand([](level_session& s, json::array others) { s.on_others_presence(others); });
  h.on_locks = on_strand([](level_session& s, json::object table) { s.on_locks(table); });
  h.on_tokens =
      on_strand([](level_session& s, fleet::link_tokens t) { s.adopt_tokens(t, "", std::nullopt); });
  participants_.set_id_prefix(settings.node + "-");
  op_seq_ = op_seq;
  op_history_.rebase(op_seq_, level_);
  fleet_op_log::host host;
  host.lost = [this](const std::string& why) { lose_ownership(why); };
  host.apply_logged = [this](const level::journal_record& r) { apply_logged(r); };
  auto log = std::make_unique<fleet_op_log>(
      std::make_unique<fleet_link>(std::move(settings), name_, op_seq, std::move(h)), name_, assets_.root(),
      op_seq, std::move(host));
  fleet_ = log.get();
  log_ = std::move(log);
  {
    std::lock_guard lock(summary_mutex_);
    summary_.fleet = true;
  }
  fleet_->link().start();
}

std::uint64_t level_session::fleet_presence_messages() const {
  return fleet_ ? fleet_->link().presence_received() : 0;
}

// A new link is made in Redis first, whichever node is asked (the tokens
// are not the owner's to keep): every node, this one included, takes the
// tokens Redis answers with, so that no node keeps a revoked one.
void level_session::fleet_regenerate_link(participant& p, participant_role role,
                                          std::optional<std::uint32_t> re) {
  std::string token;
  do token = random_token();
  while (token == tokens_.editor() || token == tokens_.viewer());
  auto made = fleet_->link().writer().regenerate_token(role == participant_role::editor, token);
  if (!made)
    return reply_error(p, error_kind::unavailable,
                       "regenerate_link: the fleet's shared state did not answer (" + made.message() +
                           "); the link is unchanged",
                       re);
  spdlog::info("session {}: {} regenerated the {} link", name_, p.id, to_string(role));
  const std::string asker = p.id;  // p moves when others leave the list
  adopt_tokens(*made, asker, re);
}

// The fleet's tokens at version t.version: a role whose token changed loses
// its clients (except the asker), and the editors get the new links. An
// older version (read before a newer one arrived) changes nothing.
void level_session::adopt_tokens(const fleet::link_tokens& t, const std::string& asker,
                                 std::optional<std::uint32_t> re) {
  if (stopped_) return;
  bool changed = false;
  if (t.version > tokens_version_) {
    tokens_version_ = t.version;
    const bool editor_changed = t.editor != tokens_.editor();
    const bool viewer_changed = t.viewer != tokens_.viewer();
    tokens_.set(t.editor, t.viewer);
    if (editor_changed) revoke_link(participant_role::editor, asker);
    if (viewer_changed) revoke_link(participant_role::viewer, asker);
    changed = editor_changed || viewer_changed;
  }
  if (!changed && asker.empty()) return;
  if (asker.empty()) spdlog::info("session {}: a link was regenerated on another node", name_);
  send_links(asker, re);
  publish_scene();
  broadcast_presence();
}

namespace {

// The object ids a list names (a lock request's "ids", a lock table's
// entry), its strings only; none when `v` is not a list.
std::optional<std::vector<std::string>> ids_in(const json::value* v) {
  if (!v || !v->is_array()) return std::nullopt;
  std::vector<std::string> ids;
  for (const json::value& id : v->as_array())
    if (id.is_string()) ids.emplace_back(id.get_string());
  return ids;
}

}  // namespace

void level_session::on_inbox(std::vector<fleet::inbox_entry> entries, bool backlog) {
  for (fleet::inbox_entry& e : entries) {
    if (!fleet_->owner() || stopped_) return;                  // the next owner reads them from the cursor
    if (!fleet::stream_id_after(e.id, inbox_done_)) continue;  // read already, in become_owner
    inbox_done_ = e.id;
    // This node's own participant (a request it sent while a replica) is
    // itself, with its undo steps; another node's is its record here.
    participant* local = e.node == fleet_->link().settings().node ? participants_.find(e.client) : nullptr;
    participant& who = local ? *local : remote_of(e.client, e.name, e.node).who;
    fleet_->handling_inbox(e.id);
    if (!e.kind.empty()) {
      // None: an unlock of all.
      const auto ids = ids_in(e.op.if_contains("ids"));
      // Lock requests sent before this node owned the session were the
      // last owner's to decide: the locks it held come from the shared state.
      if (e.kind == "lock" && ids && !backlog) take_lock(who, *ids, e.re);
      if (e.kind == "unlock" && edit_locks::unlock(who, ids ? &*ids : nullptr)) schedule_presence();
    } else if (const std::string& off = log_->read_only(); !off.empty())
      reply_error(who, error_kind::read_only, off, e.re);
    else
      dispatch_edit(who, e.op, e.re);
    fleet_->handling_inbox("");
  }
}

void level_session::on_outbox(std::vector<fleet::outbox_entry> entries) {
  for (const fleet::outbox_entry& e : entries)
    if (participant* p = participants_.find(e.client))
      if (auto c = p->client.lock()) c->deliver_text(std::make_shared<const std::string>(e.message), false);
}

// A replica's step: op r.op_seq from the log, applied as the owner did.
void level_session::apply_logged(const level::journal_record& r) {
  if (fleet_->owner() || stopped_ || r.op_seq <= op_seq_) return;
  const level::op_spec* spec = level::op_of(r.op);
  const auto handling = spec ? spec->handling : level::op_handling::document;
  const bool new_level = handling == level::op_handling::load_level;
  if (r.op_seq != op_seq_ + 1 || new_level) return resync(new_level, r.by);
  if (handling == level::op_handling::save_level) {
    const char* key = r.op.contains("name") ? "name" : "level";
    level_.name =
        r.op.contains(key) && r.op.at(key).is_string() ? std::string(r.op.at(key).get_string()) : level_.name;
    if (const json::value* f = r.op.if_contains("file"); f && f->is_string())
      if (auto file = level::resolve_under_root(assets_.root(), assets_.root(), std::string(f->get_string())))
        level_file_ = *file;
    saved_ = level_;
    ++op_seq_;
    update_summary();
    return broadcast_applied(r.by, r.op, r.re);
  }
  level::id_counters ids = ids_;
  level::edit_result e = level::apply_edit(level_, r.op, ids, {assets_, assets_.root()}, true);
  if (auto* f = std::get_if<level::edit_failure>(&e)) {
    spdlog::error("session {}: op {} from the log does not apply here: {}", name_, r.op_seq, f->message);
    return resync(false, r.by);
  }
  auto& a = std::get<level::applied_edit>(e);
  // The op is in the log already: committing it is taking the ids it used.
  const auto refused = apply_and_publish(a, r.by, r.re, [&](const render::scene&) {
    ids_ = std::move(ids);
    return std::optional<op_refusal>();
  });
  if (refused) {
    spdlog::error("session {}: op {} from the log cannot be shown here: {}", name_, r.op_seq,
                  refused->message);
    return resync(false, r.by);
  }
  follow_step(r, a);
}

// A replica keeps everyone's undo steps as the owner does, by what each
// record says it did to its maker's history, so that whichever node owns
// the session next can undo them: its own participants' in their
// participant, other nodes' in remote_.
void level_session::follow_step(const level::journal_record& r, const level::applied_edit& a) {
  if (r.step.empty()) return;
  level::undo_stacks* steps = nullptr;
  if (participant* p = participants_.find(r.by))
    steps = &p->steps;
  else
    steps = &remote_of(r.by, r.name, "").who.steps;
  const level::history_author by{r.by, r.name};
  if (r.step == "undo" || r.step == "redo")
    history_.undone_elsewhere(*steps, by, r.step == "redo", a, r.op_seq);
  else
    history_.edited(*steps, by, a, r.op_seq, 0, r.step == "merge");
}

// The owner's (or a replica's) record of a participant of another node.
level_session::remote_participant& level_session::remote_of(const std::string& client,
                                                            const std::string& name,
                                                            const std::string& node) {
  auto [it, added] = remote_.try_emplace(client);
  remote_participant& r = it->second;
  if (added) {
    r.who.id = client;
    r.who.role = participant_role::editor;  // the node it came from let an editor send it
  }
  if (!name.empty()) r.who.name = name;
  if (!node.empty()) r.node = node;
  return r;
}

// The session's state read again from Redis: after a gap in the log (a
// snapshot overtook this replica) or a new level. Everyone is sent the
// whole scene, as for a loaded level.
void level_session::resync(bool new_level, const std::string& by) {
  auto loaded = fleet_->link().writer().load();
  if (!loaded || !*loaded) {
    spdlog::error("session {}: cannot read its state from the fleet ({})", name_,
                  loaded ? "it is gone" : loaded.message());
    return;
  }
  level::stored_session& stored = (*loaded)->session;
  level::id_counters ids;
  level::replayed_session r = level::replay(std::move(stored), ids, {assets_, assets_.root()});
  log_warnings(r.warnings);
  auto opened = level::open_session_level(r.level, "the level", assets_, std::nullopt);
  if (auto* f = std::get_if<level::open_failure>(&opened)) {
    spdlog::error("session {}: its level from the fleet does not open here: {}", name_, f->message);
    return;
  }
  auto& next = std::get<level::session_level>(opened);
  log_warnings(next.warnings);
  const level::level_doc before = level_;
  level_ = std::move(next.level);
  level_file_.reset();
  if (r.level_file)
    if (auto f = level::resolve_under_root(assets_.root(), assets_.root(), *r.level_file)) level_file_ = *f;
  ids_ = ids;
  op_seq_ = r.op_seq;
  op_history_.rebase(op_seq_, level_);  // the ops in between were not seen here
  // Nor were their undo steps: everyone's steps before them may name
  // objects those ops changed or removed.
  for (participant& p : participants_.list()) p.steps.clear();
  for (auto& entry : remote_) entry.second.who.steps.clear();
  fleet_->link().followed_to(op_seq_);
  if (new_level) {
    saved_ = level_;
    ++level_generation_;
    history_.forget_changes();
    participants_.start_afresh(level_.spawn);
    tracks_.clear();
  }
  install_scene(std::move(next.scene), new_level ? level::level_doc{} : before);
  update_summary();
  spdlog::info("session {}: read again from the fleet at op {}", name_, op_seq_);
  json::object out;
  out["op"] = "load_level";
  out["level"] = level_.name;
  out["scene"] = level::scene_to_json(level_);
  broadcast_applied(by, std::move(out), std::nullopt);
  if (new_level) broadcast_presence();
}

// The other nodes' participants changed. The owner drops the locks of those
// of its remote participants who were listed and are not any more: they
// left, or their node's entry expired (it died).
void level_session::on_others_presence(const json::array& others) {
  participants_.set_guests(others);
  publish_scene();  // their avatars
  if (fleet_->owner())
    for (auto& entry : remote_) {
      // A name, not a structured binding: clang 14 lets no lambda capture one.
      const std::string& id = entry.first;
      auto& r = entry.second;
      const bool listed = std::any_of(others.begin(), others.end(), [&](const json::value& e) {
        const json::value* v = e.is_object() ? e.as_object().if_contains("id") : nullptr;
        return v && v->is_string() && v->get_string() == id;
      });
      if (listed) r.seen = true;
      if (!listed && r.seen) r.who.locks.clear();
    }
  schedule_presence();
}

// A replica shows its participants the locks the owner holds for them.
void level_session::on_locks(const json::object& table) {
  if (fleet_->owner() || stopped_) return;
  bool changed = false;
  for (participant& p : participants_.list()) {
    std::vector<std::string> held = ids_in(table.if_contains(p.id)).value_or(std::vector<std::string>{});
    std::vector<std::string> had;
    for (const held_lock& l : p.locks) had.push_back(l.object);
    if (had == held) continue;
    p.locks.clear();
    for (std::string& id : held) p.locks.push_back(held_lock{std::move(id), 0, edit_locks::clock::now()});
    changed = true;
  }
  if (changed) schedule_presence();
}

// Every lock the owner holds, this node's participants' and other nodes':
// what replicas show and the next owner takes over.
std::string level_session::locks_json() const {
  json::object table;
  const auto add = [&](const participant& p) {
    if (p.locks.empty()) return;
    json::array& list = table[p.id].emplace_array();
    for (const held_lock& l : p.locks) list.push_back(json::value(l.object));
  };
  for (const participant& p : participants_.list()) add(p);
  for (const auto& entry : remote_) add(entry.second.who);
  return json::serialize(table);
}

// This node's participants, and as the owner the locks, for the other nodes.
void level_session::share_presence() {
  fleet_->link().set_local_presence(json::serialize(participants_.own_json()),
                                    fleet_->owner() ? locks_json() : std::string());
}

void level_session::become_owner(fleet::lease held, std::uint64_t op_seq, const json::object& locks) {
  if (stopped_) return;
  if (op_seq_ != op_seq) resync(false, "");
  fleet_->own(held, op_seq_);
  // The last owner's locks go on, each a hold of its own, renewed now (a
  // holder that is gone lets them fall idle); an object that is gone is
  // nobody's.
  for (participant& p : participants_.list()) p.locks.clear();
  for (auto& entry : remote_) entry.second.who.locks.clear();
  for (const auto& [client, ids] : locks) {
    std::vector<std::string> objects = ids_in(&ids).value_or(std::vector<std::string>{});
    std::erase_if(objects, [&](const std::string& id) { return !has_object(id); });
    if (objects.empty()) continue;
    const std::string id(client);
    participant* p = participants_.find(id);
    locks_.lock(p ? *p : remote_of(id, "", "").who, objects);
  }
  schedule_lock_expiry();
  schedule_presence();
  {
    std::lock_guard lock(summary_mutex_);
    summary_.owner = true;
  }
  // The edits waiting in the inbox come first: this node's own clients'
  // among them (sent there while it was a replica) would otherwise be
  // applied after the edits those clients send from now on, which this
  // node applies at once. The link reads them again; on_inbox skips them.
  auto cursor = fleet_->link().writer().cursor();
  if (!cursor) return;
  inbox_done_ = *cursor;
  for (;;) {
    auto backlog = fleet_->link().writer().inbox_after(inbox_done_, 500);
    if (!backlog || backlog->empty() || !fleet_->owner()) return;
    const std::string last = backlog->back().id;
    on_inbox(std::move(*backlog), true);
    inbox_done_ = last;  // an unreadable entry is skipped, not read again
  }
}

void level_session::lose_ownership(const std::string& why) {
  if (!fleet_->owner()) return;
  spdlog::warn("session {}: this node no longer owns it ({}); it follows the log from op {}", name_, why,
               op_seq_);
  fleet_->disown(op_seq_);
  // The locks this node held go with the lease (the next owner takes
  // them over from the fleet's shared state); everyone's undo steps stay,
  // kept from the log as a replica keeps them.
  for (auto& entry : remote_) entry.second.who.locks.clear();
  std::lock_guard lock(summary_mutex_);
  summary_.owner = false;
}

}  // namespace roomcast::server
