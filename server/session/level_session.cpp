#include "server/session/level_session.hpp"

#include <algorithm>
#include <filesystem>
#include <set>

#include <spdlog/spdlog.h>
#include <boost/asio/post.hpp>
#include <boost/json/serialize.hpp>

#include "level/level_writer.hpp"
#include "level/scene_builder.hpp"
#include "server/session/messages.hpp"

namespace roomcast::server {
namespace {

namespace json = boost::json;
namespace asio = boost::asio;

constexpr auto sprite_period = std::chrono::microseconds(1000000 / 30);
constexpr auto presence_period = std::chrono::milliseconds(100);
constexpr auto avatar_period = std::chrono::microseconds(1000000 / 30);

std::vector<sprite_track> tracks_of(const level::level_doc& level) {
  std::vector<sprite_track> tracks;
  for (const level::sprite_doc& s : level.sprites) tracks.push_back(make_track(s));
  return tracks;
}

}  // namespace

level_session::level_session(asio::io_context& ioc, std::string name, level::session_level opened,
                             metrics& stats, level::asset_store& assets,
                             std::optional<std::filesystem::path> level_file, token_pair tokens)
    : strand_(asio::make_strand(ioc)),
      name_(std::move(name)),
      level_(std::move(opened.level)),
      stats_(stats),
      assets_(assets),
      level_file_(std::move(level_file)),
      saved_(level_),
      tokens_(std::move(tokens)),
      persistence_(name_, assets.root(), [this](const std::string& why) { turn_editing_off(why); }),
      log_(std::make_unique<journal_op_log>(persistence_)),
      scene_(std::move(opened.scene), level_),
      tracks_(tracks_of(level_)),
      sprite_timer_(strand_),
      lock_timer_(strand_),
      presence_pace_(strand_, presence_period),
      avatar_pace_(strand_, avatar_period) {
  log_warnings(opened.warnings);
  if (auto w = scene_.spawn_warning()) log_warnings({*w});
  ids_.observe(level_);
  op_history_.rebase(0, level_);
  summary_.level = level_.name;
  stats_.sessions.fetch_add(1);
}

level_session::~level_session() {
  stats_.sessions.fetch_sub(1);
}

void level_session::log_warnings(const std::vector<std::string>& warnings) const {
  for (const std::string& w : warnings) spdlog::warn("session {}: {}", name_, w);
}

level_session::summary level_session::info() const {
  std::lock_guard lock(summary_mutex_);
  return summary_;
}

void level_session::update_summary() {
  std::set<std::string> assets;
  const auto add = [&](const std::string& name) {
    if (!name.empty()) assets.insert(std::filesystem::path(name).lexically_normal().generic_string());
  };
  for (const auto& m : level_.models) {
    add(m.asset);
    add(m.texture);
  }
  for (const auto& s : level_.sprites) add(s.texture);
  std::lock_guard lock(summary_mutex_);
  summary_.level = level_.name;
  summary_.participants = participants_.size();
  summary_.people.clear();
  for (const participant& p : participants_.list()) summary_.people.push_back({p.id, p.name, p.role});
  summary_.assets.assign(assets.begin(), assets.end());
}

void level_session::reload_assets() {
  asio::post(strand_, [self = shared_from_this()] {
    if (self->stopped_) return;
    auto built = level::build_scene(self->level_, self->assets_.root(), self->assets_);
    if (!built) {
      spdlog::warn("session {}: the level's assets could not be loaded again: {}", self->name_,
                   built.message());
      return;
    }
    self->log_warnings(built->warnings);
    self->install_scene(std::move(built->scene), self->level_);
  });
}

void level_session::start() {
  asio::post(strand_, [self = shared_from_this()] {
    self->started_ = true;
    self->last_sprite_tick_ = clock::now();
    self->do_sprite_tick();
  });
}

void level_session::persist_to(persistence p) {
  asio::post(strand_, [self = shared_from_this(), p = std::move(p)]() mutable {
    self->op_seq_ = p.op_seq;
    if (p.ids) self->ids_ = *p.ids;
    // The flusher's thread sends what the disk holds; a refusal goes to the strand.
    auto flushed = [held = self->held_, strand = self->strand_, weak = self->weak_from_this()](
                       std::uint64_t durable, const std::string& error) {
      if (error.empty()) return held->release(durable);
      asio::post(strand, [weak, durable, error] {
        if (auto s = weak.lock()) s->on_flushed(durable, error);
      });
    };
    if (p.store) self->held_->start_at(p.op_seq);
    self->persistence_.attach(std::move(p.store), p.snapshot_every, p.failure, p.op_seq, std::move(flushed));
    self->seed_history(p);
  });
}

void level_session::stop() {
  asio::post(strand_, [self = shared_from_this()] {
    self->stopped_ = true;
    self->sprite_timer_.cancel();
    self->presence_pace_.cancel();
    self->avatar_pace_.cancel();
    self->lock_timer_.cancel();
    self->log_->at_stop(self->op_seq_, self->level_, self->level_file_);
    // at_stop waited for the disk: what it holds is announced before everyone goes.
    self->on_flushed(self->log_->durable_seq(), self->log_->read_only());
    self->participants_.for_each_client(
        [](const participant&, session_client& c) { c.disconnect(end_code::stopping); });
  });
}

void level_session::join(participant_info who, std::optional<std::uint32_t> re,
                         std::function<void(joined)> done) {
  asio::post(strand_, [self = shared_from_this(), who = std::move(who), re,
                       done = std::move(done)]() mutable {
    if (self->stopped_) return;
    const auto exists = [&](const std::string& id) { return self->has_object(id); };
    const auto arrived = self->participants_.join(std::move(who), self->level_.spawn, exists);
    if (!arrived.who) {
      joined refused;
      refused.refused = "session " + self->name_ + " is full: " + std::to_string(self->participants_.max()) +
                        " participants (the server's --max-clients-per-session)";
      return done(std::move(refused));
    }
    const participant& p = *arrived.who;
    // Their old connection, not yet seen to drop, is theirs no longer.
    if (arrived.replaced) arrived.replaced->disconnect(end_code::replaced);
    self->update_summary();
    auto text = std::make_shared<const std::string>(self->welcome(p, arrived.resumed, re));
    spdlog::info("session {}: {} {} as {} ({} participants)", self->name_, p.id,
                 arrived.resumed ? "resumed" : "joined", to_string(p.role), self->participants_.size());
    self->publish_scene();  // its avatar, and its selection if it resumed one
    done(joined{p.id, std::move(text), self->scene_.current(), p.camera, {}, p.flying, p.connection});
    self->broadcast_presence();
  });
}

std::string level_session::welcome(const participant& p, bool resumed,
                                   std::optional<std::uint32_t> re) const {
  json::object w;
  w["type"] = "welcome";
  set_re(w, re);
  w["protocol"] = 1;
  w["client_id"] = p.id;
  w["session"] = name_;
  if (!node_.empty()) w["node"] = node_;
  w["role"] = to_string(p.role);
  w["scene"] = level::scene_to_json(level_);
  w["level"] = level_.name;  // the scene object leaves the name out; set_level changes it
  w["unsaved"] = level_ != saved_;
  w["op_seq"] = op_seq_;
  w["participants"] = participants_.to_json();
  w["camera"] = camera_to_json(p.camera);
  w["mode"] = p.flying ? "fly" : "walk";
  w["resume"] = p.resume_token;
  w["resumed"] = resumed;
  w["changes"] = history_.changes_json();
  if (!log_->read_only().empty()) w["read_only"] = log_->read_only();
  if (fleet_) w["owner"] = fleet_->owner();  // fleet mode: whether this node owns the session
  if (p.role == participant_role::editor) w["links"] = links_json();
  return json::serialize(w);
}

void level_session::leave(std::string client_id, std::uint64_t connection) {
  asio::post(strand_, [self = shared_from_this(), client_id = std::move(client_id), connection] {
    // Kept a while, so that a client whose connection dropped can resume.
    if (!self->participants_.leave(client_id, connection)) return;
    self->update_summary();
    if (!self->stopped_) self->publish_scene();
    spdlog::info("session {}: {} left ({} participants)", self->name_, client_id, self->participants_.size());
    if (!self->stopped_) self->broadcast_presence();
  });
}

void level_session::update_camera(std::string client_id, level::camera_doc camera, bool flying) {
  asio::post(strand_, [self = shared_from_this(), client_id = std::move(client_id), camera, flying] {
    participant* p = self->participants_.find(client_id);
    if (!p || (p->camera == camera && p->flying == flying)) return;
    p->camera = camera;
    p->flying = flying;
    self->schedule_presence();
    self->schedule_avatars();
  });
}

void level_session::select(std::string client_id, std::vector<std::string> ids,
                           std::optional<std::uint32_t> re) {
  asio::post(
      strand_, [self = shared_from_this(), client_id = std::move(client_id), ids = std::move(ids), re] {
        participant* p = self->participants_.find(client_id);
        if (!p) return;
        for (const std::string& id : ids)
          if (!self->has_object(id))
            return self->reply_error(*p, error_kind::not_found, "select: no object \"" + id + "\"", re);
        if (selected(*p) == ids) return;
        set_selection(*p, std::move(ids));
        self->publish_scene();
        self->schedule_presence();
      });
}

void level_session::reply_error(const participant& p, error_kind kind, const std::string& message,
                                std::optional<std::uint32_t> re) {
  // Behind the applied it may follow, so that answers keep their order.
  if (auto c = p.client.lock())
    return held_->hold(
        {0, {c}, {}, re, std::make_shared<const std::string>(error_message(kind, message, re))});
  // A participant of another node (fleet mode): the answer goes to its node.
  if (auto it = remote_.find(p.id); it != remote_.end() && &it->second.who == &p)
    fleet_->answer(it->second.node, p.id, error_message(kind, message, re));
}

bool level_session::has_object(const std::string& id) const {
  const auto same = [&](const auto& o) { return o.id == id; };
  return std::any_of(level_.models.begin(), level_.models.end(), same) ||
         std::any_of(level_.sprites.begin(), level_.sprites.end(), same) ||
         std::any_of(level_.lights.begin(), level_.lights.end(), same);
}

// Records already written stay; what cannot be written is refused, so that
// nobody sees an edit the disk does not hold. Every editor is told.
void level_session::turn_editing_off(const std::string& read_only) {
  spdlog::error("session {}: {}", name_, read_only);
  stats_.sessions_read_only.fetch_add(1);
  participants_.send_editors(
      std::make_shared<const std::string>(error_message(error_kind::read_only, read_only, std::nullopt)));
}

json::object level_session::links_json() const {
  return json::object{{"editor", link_base_ + session_link(name_, tokens_.editor())},
                      {"viewer", link_base_ + session_link(name_, tokens_.viewer())}};
}

void level_session::regenerate_link(std::string client_id, participant_role role,
                                    std::optional<std::uint32_t> re) {
  asio::post(strand_, [self = shared_from_this(), client_id = std::move(client_id), role, re] {
    participant* p = self->participants_.find(client_id);
    if (!p || self->stopped_) return;
    if (p->role != participant_role::editor)
      return self->reply_error(*p, error_kind::forbidden, "regenerate_link: viewers cannot change links", re);
    if (self->fleet_) return self->fleet_regenerate_link(*p, role, re);
    self->tokens_.regenerate(role);
    if (auto w = self->persistence_.write_meta(self->tokens_.editor(), self->tokens_.viewer()); !w)
      spdlog::error("session {}: the new link is not saved, a restart brings the old one back: {}",
                    self->name_, w.message());
    spdlog::info("session {}: {} regenerated the {} link", self->name_, client_id, to_string(role));
    self->revoke_link(role, client_id);
    self->send_links(client_id, re);
    self->publish_scene();
    self->broadcast_presence();
  });
}

void level_session::revoke_link(participant_role role, const std::string& keep) {
  const auto told = std::make_shared<const std::string>(
      error_message(error_kind::unauthorized,
                    "the " + std::string(to_string(role)) +
                        " link of this session was regenerated; ask an editor for the new one",
                    std::nullopt));
  // Not kept to resume: the old link is dead.
  for_each_client(participants_.drop_role(role, keep), [&](const participant&, session_client& c) {
    c.deliver_text(told, false);
    c.disconnect(end_code::link_regenerated);
  });
  update_summary();
}

void level_session::remove_participant(std::string client_id, std::string id,
                                       std::optional<std::uint32_t> re) {
  asio::post(strand_, [self = shared_from_this(), client_id = std::move(client_id), id = std::move(id), re] {
    participant* p = self->participants_.find(client_id);
    if (!p || self->stopped_) return;
    if (p->role != participant_role::editor)
      return self->reply_error(*p, error_kind::forbidden, "remove_participant: viewers cannot remove anyone",
                               re);
    if (id == client_id)
      return self->reply_error(*p, error_kind::invalid_argument,
                               "remove_participant.id: that is you; close the page to leave", re);
    // Not kept to resume: the secret their welcome gave them dies here.
    auto gone = self->participants_.remove(id);
    if (!gone)
      return self->reply_error(*self->participants_.find(client_id), error_kind::not_found,
                               "remove_participant.id: nobody \"" + id + "\" is connected to this node", re);
    spdlog::info("session {}: {} removed {}", self->name_, client_id, id);
    if (auto c = gone->client.lock()) c->disconnect(end_code::removed);
    json::object reply{{"type", "removed"}, {"id", id}};
    set_re(reply, re);
    if (participant* asker = self->participants_.find(client_id); asker)
      if (auto c = asker->client.lock())
        c->deliver_text(std::make_shared<const std::string>(json::serialize(reply)), false);
    self->update_summary();
    self->publish_scene();
    self->broadcast_presence();
  });
}

// Every editor gets the new links; the one who asked, as the reply.
void level_session::send_links(const std::string& asker, std::optional<std::uint32_t> re) const {
  json::object links = links_json();
  links["type"] = "links";
  const auto text = std::make_shared<const std::string>(json::serialize(links));
  set_re(links, re);
  const auto reply = std::make_shared<const std::string>(json::serialize(links));
  participants_.for_each_client([&](const participant& q, session_client& c) {
    if (q.role == participant_role::editor) c.deliver_text(q.id == asker ? reply : text, false);
  });
}

// Sprites the edit did not touch keep walking from where they are; changed
// and new ones start their track afresh.
void level_session::install_scene(render::scene scene, const level::level_doc& before) {
  std::vector<sprite_track> tracks;
  tracks.reserve(level_.sprites.size());
  for (const level::sprite_doc& s : level_.sprites) {
    const auto it = std::find(before.sprites.begin(), before.sprites.end(), s);
    const auto j = std::size_t(it - before.sprites.begin());
    tracks.push_back(it != before.sprites.end() && j < tracks_.size() ? tracks_[j] : make_track(s));
  }
  tracks_ = std::move(tracks);
  update_summary();
  scene_.publish(std::move(scene), level_, level_generation_, participants_, tracks_);
  const bool moving =
      std::any_of(tracks_.begin(), tracks_.end(), [](const sprite_track& t) { return t.moving; });
  if (moving && started_ && !sprites_running_ && !stopped_) {
    last_sprite_tick_ = clock::now();
    do_sprite_tick();
  }
}

// Everyone's selection and avatar and the sprites where they walk, in a new
// version of the same scene.
void level_session::publish_scene() {
  scene_.publish(participants_, tracks_);
}

void level_session::broadcast_presence() {
  presence_pace_.ran();
  if (fleet_) share_presence();
  participants_.send_all(std::make_shared<const std::string>(participants_.presence_message()), true);
}

// At most one presence message per presence_period while cameras move.
void level_session::schedule_presence() {
  if (stopped_) return;
  presence_pace_.request([self = shared_from_this()] {
    if (!self->stopped_) self->broadcast_presence();
  });
}

// Cameras move often: the avatars follow at most avatar_period apart.
void level_session::schedule_avatars() {
  if (stopped_) return;
  avatar_pace_.request([self = shared_from_this()] {
    if (self->stopped_) return;
    self->avatar_pace_.ran();
    self->publish_scene();
    // Other nodes draw the avatars as often as this one does.
    if (self->fleet_) self->share_presence();
  });
}

void level_session::do_sprite_tick() {
  if (stopped_) return;
  const auto now = clock::now();
  const double dt = std::chrono::duration<double>(now - last_sprite_tick_).count();
  last_sprite_tick_ = now;
  bool any_moving = false;
  for (sprite_track& t : tracks_) {
    advance(t, dt);
    any_moving = any_moving || t.moving;
  }
  if (sprites_running_) publish_scene();
  sprites_running_ = any_moving;
  if (!any_moving) return;
  sprite_timer_.expires_after(sprite_period);
  sprite_timer_.async_wait([self = shared_from_this()](boost::system::error_code ec) {
    if (!ec) self->do_sprite_tick();
  });
}

}  // namespace roomcast::server
