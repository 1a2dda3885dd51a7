#include "server/level_session.hpp"

#include <algorithm>
#include <array>

#include <spdlog/spdlog.h>
#include <boost/asio/post.hpp>
#include <boost/json/serialize.hpp>

#include "server/messages.hpp"

namespace roomcast::server {
namespace {

namespace json = boost::json;
namespace asio = boost::asio;

constexpr auto sprite_period = std::chrono::microseconds(1000000 / 30);
constexpr auto presence_period = std::chrono::milliseconds(100);

// Distinct colours for participants' markers, in the order they are handed out.
constexpr std::array<const char*, 12> palette{"#e6194b", "#3cb44b", "#4363d8", "#f58231",
                                              "#911eb4", "#46f0f0", "#f032e6", "#bcf60c",
                                              "#ffe119", "#008080", "#e6beff", "#9a6324"};

}  // namespace

level_session::level_session(asio::io_context& ioc, std::string name, level_doc level, render::scene scene,
                             metrics& stats)
    : strand_(asio::make_strand(ioc)),
      name_(std::move(name)),
      level_(std::move(level)),
      stats_(stats),
      sprite_timer_(strand_),
      presence_timer_(strand_) {
  auto snap = std::make_shared<scene_snapshot>();
  snap->scene = std::move(scene);
  snap->version = 1;
  for (const model_doc& m : level_.models) snap->model_ids.push_back(m.id);
  for (const sprite_doc& s : level_.sprites) {
    snap->sprite_ids.push_back(s.id);
    tracks_.push_back(make_track(s));
  }
  snapshot_ = std::move(snap);
  stats_.sessions.fetch_add(1);
}

level_session::~level_session() {
  stats_.sessions.fetch_sub(1);
}

void level_session::start() {
  asio::post(strand_, [self = shared_from_this()] {
    self->last_sprite_tick_ = clock::now();
    self->do_sprite_tick();
  });
}

void level_session::stop() {
  asio::post(strand_, [self = shared_from_this()] {
    self->stopped_ = true;
    self->sprite_timer_.cancel();
    self->presence_timer_.cancel();
    for (const participant& p : self->participants_)
      if (auto c = p.client.lock()) c->disconnect(boost::beast::websocket::close_code::going_away);
  });
}

void level_session::join(participant_info who, std::optional<std::uint32_t> re,
                         std::function<void(joined)> done) {
  asio::post(strand_, [self = shared_from_this(), who = std::move(who), re,
                       done = std::move(done)]() mutable {
    if (self->stopped_) return;
    participant p;
    p.id = "c" + std::to_string(self->next_client_++);
    p.name = who.name.empty() ? "Guest " + p.id.substr(1) : std::move(who.name);
    p.color = self->pick_color();
    p.role = who.role;
    p.camera = self->level_.spawn;
    p.client = std::move(who.client);
    self->participants_.push_back(p);

    json::object w;
    w["type"] = "welcome";
    set_re(w, re);
    w["protocol"] = 1;
    w["client_id"] = p.id;
    w["session"] = self->name_;
    w["role"] = to_string(p.role);
    w["scene"] = scene_to_json(self->level_);
    w["op_seq"] = 0;
    w["participants"] = self->participants_json();
    w["camera"] = camera_to_json(p.camera);
    spdlog::info("session {}: {} joined as {} ({} participants)", self->name_, p.id, to_string(p.role),
                 self->participants_.size());
    done(joined{p.id, std::make_shared<const std::string>(json::serialize(w)), self->snapshot_, p.camera});
    self->broadcast_presence();
  });
}

void level_session::leave(std::string client_id) {
  asio::post(strand_, [self = shared_from_this(), client_id = std::move(client_id)] {
    auto& ps = self->participants_;
    const auto it =
        std::find_if(ps.begin(), ps.end(), [&](const participant& p) { return p.id == client_id; });
    if (it == ps.end()) return;
    ps.erase(it);
    spdlog::info("session {}: {} left ({} participants)", self->name_, client_id, ps.size());
    if (!self->stopped_) self->broadcast_presence();
  });
}

void level_session::update_camera(std::string client_id, camera_doc camera) {
  asio::post(strand_, [self = shared_from_this(), client_id = std::move(client_id), camera] {
    participant* p = self->find(client_id);
    if (!p || p->camera == camera) return;
    p->camera = camera;
    self->schedule_presence();
  });
}

void level_session::select(std::string client_id, std::optional<std::string> id,
                           std::optional<std::uint32_t> re) {
  asio::post(strand_, [self = shared_from_this(), client_id = std::move(client_id), id = std::move(id), re] {
    participant* p = self->find(client_id);
    if (!p) return;
    if (id && !self->has_object(*id)) {
      if (auto c = p->client.lock())
        c->deliver_text(std::make_shared<const std::string>(
                            error_message(error_kind::not_found, "select.id: no object \"" + *id + "\"", re)),
                        false);
      return;
    }
    if (p->selection == id) return;
    p->selection = id;
    self->schedule_presence();
  });
}

level_session::participant* level_session::find(const std::string& id) {
  for (participant& p : participants_)
    if (p.id == id) return &p;
  return nullptr;
}

bool level_session::has_object(const std::string& id) const {
  const auto same = [&](const auto& o) { return o.id == id; };
  return std::any_of(level_.models.begin(), level_.models.end(), same) ||
         std::any_of(level_.sprites.begin(), level_.sprites.end(), same) ||
         std::any_of(level_.lights.begin(), level_.lights.end(), same);
}

std::string level_session::pick_color() const {
  for (const char* c : palette)
    if (std::none_of(participants_.begin(), participants_.end(),
                     [&](const participant& p) { return p.color == c; }))
      return c;
  return palette[participants_.size() % palette.size()];
}

json::array level_session::participants_json() const {
  json::array list;
  for (const participant& p : participants_) {
    json::object e;
    e["id"] = p.id;
    e["name"] = p.name;
    e["role"] = to_string(p.role);
    e["color"] = p.color;
    e["camera"] = camera_to_json(p.camera);
    if (p.selection)
      e["selection"] = *p.selection;
    else
      e["selection"] = nullptr;
    list.push_back(std::move(e));
  }
  return list;
}

std::string level_session::presence_message() const {
  json::object out;
  out["type"] = "presence";
  out["participants"] = participants_json();
  return json::serialize(out);
}

void level_session::broadcast_presence() {
  presence_pending_ = false;
  last_presence_ = clock::now();
  const auto text = std::make_shared<const std::string>(presence_message());
  for (const participant& p : participants_)
    if (auto c = p.client.lock()) c->deliver_text(text, true);
}

// At most one presence message per presence_period while cameras move: the
// first change after a quiet spell goes out at once, later ones wait their turn.
void level_session::schedule_presence() {
  if (presence_pending_ || stopped_) return;
  presence_pending_ = true;
  presence_timer_.expires_at(std::max(clock::now(), last_presence_ + presence_period));
  presence_timer_.async_wait(
      [self = shared_from_this()](boost::system::error_code ec) { self->on_presence_timer(ec); });
}

void level_session::on_presence_timer(boost::system::error_code ec) {
  if (ec || stopped_ || !presence_pending_) return;
  broadcast_presence();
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
  sprite_timer_.async_wait(
      [self = shared_from_this()](boost::system::error_code ec) { self->on_sprite_timer(ec); });
}

void level_session::on_sprite_timer(boost::system::error_code ec) {
  if (ec) return;
  do_sprite_tick();
}

void level_session::publish_scene() {
  auto next = std::make_shared<scene_snapshot>(*snapshot_);
  next->version = snapshot_->version + 1;
  for (std::size_t i = 0; i < tracks_.size() && i < next->scene.sprites.size(); ++i) {
    const vec3& p = tracks_[i].position;
    next->scene.sprites[i].position = {float(p[0]), float(p[1]), float(p[2])};
  }
  snapshot_ = std::move(next);
  for (const participant& p : participants_)
    if (auto c = p.client.lock()) c->deliver_scene(snapshot_);
}

}  // namespace roomcast::server
