#include "server/session/client_session.hpp"

#include <algorithm>
#include <type_traits>
#include <utility>
#include <variant>

#include <spdlog/spdlog.h>
#include <boost/asio/post.hpp>
#include <boost/json/serialize.hpp>
#include <glm/geometric.hpp>

#include "server/session/messages.hpp"
#include "server/session/scene_publisher.hpp"

namespace roomcast::server {
namespace {

namespace asio = boost::asio;
namespace json = boost::json;

// Messages that arrive between hello and welcome wait; beyond this many they are refused.
constexpr std::size_t max_early_messages = 64;

// Metres; see start_render.
constexpr float min_avatar_distance = 0.6f;

// The message table: what client_session::handle checks before it calls a
// command's handler (the on overloads). A command a viewer may not send has
// its refusal here, the one place the role is checked (level_session takes
// an edit from a client_session, or from the owner's inbox, whose entries an
// editor's node sent); an input command (it moves the
// camera or changes the view) has its seq written into the next frame's
// header. A command not listed is open to viewers and not input.
struct message_rule {
  std::string_view viewer_refusal{};  // empty: viewers may send it
  bool input = false;
};
template <class Command>
constexpr message_rule rule_for{};
template <>
constexpr message_rule rule_for<key_cmd>{.input = true};
template <>
constexpr message_rule rule_for<keys_cmd>{.input = true};
template <>
constexpr message_rule rule_for<look_cmd>{.input = true};
template <>
constexpr message_rule rule_for<set_camera_cmd>{.input = true};
template <>
constexpr message_rule rule_for<view_cmd>{.input = true};
template <>
constexpr message_rule rule_for<mode_cmd>{.input = true};
template <>
constexpr message_rule rule_for<hide_cmd>{.input = true};
template <>
constexpr message_rule rule_for<regenerate_link_cmd>{.viewer_refusal =
                                                         "regenerate_link: viewers cannot change links"};
template <>
constexpr message_rule rule_for<remove_participant_cmd>{
    .viewer_refusal = "remove_participant: viewers cannot remove anyone"};
template <>
constexpr message_rule rule_for<handles_cmd>{.viewer_refusal = "handles: viewers cannot edit"};
template <>
constexpr message_rule rule_for<edit_cmd>{.viewer_refusal = "edit: viewers cannot edit"};
template <>
constexpr message_rule rule_for<lock_cmd>{.viewer_refusal = "lock: viewers cannot edit"};
template <>
constexpr message_rule rule_for<unlock_cmd>{.viewer_refusal = "unlock: viewers cannot edit"};

std::shared_ptr<const std::string> shared_text(std::string s) {
  return std::make_shared<const std::string>(std::move(s));
}

std::shared_ptr<const render::scene> scene_of(const std::shared_ptr<const scene_snapshot>& snap) {
  return {snap, &snap->scene};  // shares the snapshot's ownership
}

json::array json_dvec3(const glm::dvec3& v) {
  return json_vec3(level::vec3{v.x, v.y, v.z});
}

// What a pick found, as "picked" names it (docs/protocol.md "Picking"). A
// handle carries its centre and axes, so the page drags along what was drawn.
json::value picked_object(const level::pick_hit& hit, const scene_snapshot& scene,
                          const render::handle_set& h) {
  if (hit.handle) {
    json::object out{
        {"kind", "handle"},
        {"handle", render::to_string(hit.handle->first)},
        {"axis", render::to_string(hit.handle->second)},
        {"centre", json_dvec3(h.centre)},
        {"axes", json::array{json_dvec3(h.axes[0]), json_dvec3(h.axes[1]), json_dvec3(h.axes[2])}}};
    return out;
  }
  const auto& ids = hit.light ? scene.light_ids : hit.sprite ? scene.sprite_ids : scene.model_ids;
  if (hit.index >= ids.size()) return nullptr;
  return json::object{{"kind", hit.light    ? "light"
                               : hit.sprite ? "sprite"
                                            : "model"},
                      {"id", ids[hit.index]}};
}

}  // namespace

client_session::client_session(asio::any_io_executor strand, client_link& link, server_state& state)
    : strand_(strand),
      link_(link),
      state_(state),
      rate_limit_(state.messages_per_second),
      stream_(state.default_view, state.max_unacked_frames, state.max_send_window,
              state.half_size_under_load),
      wake_timer_(strand) {}

void client_session::on_text(std::string_view text) {
  if (closed_) return;
  parse_result parsed = parse_client_message(text);
  if (const auto* e = std::get_if<protocol_error>(&parsed)) {
    link_.send_text(shared_text(error_message(*e)));
    return;
  }
  client_message& m = std::get<client_message>(parsed);
  // An ack of a frame in flight is exempt: dropping one would stop the
  // client's frames for good. One that acks nothing (again, or a frame never
  // sent) counts like any other message, so a flood of them is bounded.
  const auto* ack = std::get_if<ack_cmd>(&m.cmd);
  if (!(ack && stream_.covers(ack->frame)) && !take_rate_token(m.seq)) return;
  if (phase_ != phase::joined && !std::holds_alternative<hello_cmd>(m.cmd)) {
    if (phase_ != phase::joining)
      return reply_error(error_kind::not_joined, "the first message must be hello", m.seq);
    if (early_.size() >= max_early_messages)
      return reply_error(error_kind::rate_limited, "too many messages before welcome", m.seq);
    early_.push_back(std::move(m));
    return;
  }
  handle(std::move(m));
}

bool client_session::take_rate_token(std::optional<std::uint32_t> seq) {
  bool reply = false;
  if (rate_limit_.take(clock::now(), seq.has_value(), reply)) return true;
  state_.stats.messages_rate_limited.fetch_add(1);
  if (reply) reply_error(error_kind::rate_limited, rate_limit_.refusal(), seq);
  return false;
}

void client_session::handle(client_message&& m) {
  const level::camera_doc before = rig_.camera();
  const bool shown = std::visit(
      [&](auto& cmd) {
        constexpr message_rule rule = rule_for<std::decay_t<decltype(cmd)>>;
        if (!rule.viewer_refusal.empty() && role_ == participant_role::viewer) {
          reply_error(error_kind::forbidden, std::string(rule.viewer_refusal), m.seq);
          return false;
        }
        if (!on(cmd, m.seq)) return false;
        if (rule.input && m.seq) last_input_seq_ = *m.seq;
        return true;
      },
      m.cmd);
  if (!shown) return;
  if (rig_.camera() != before) camera_changed();
  maybe_render();
}

bool client_session::on(key_cmd& k, std::optional<std::uint32_t>) {
  rig_.key(k.code, k.down, clock::now());
  return true;
}

bool client_session::on(keys_cmd& k, std::optional<std::uint32_t>) {
  rig_.keys(k.down, clock::now());
  return true;
}

bool client_session::on(look_cmd& l, std::optional<std::uint32_t>) {
  rig_.advance(clock::now());
  rig_.look(l.dyaw, l.dpitch);
  return true;
}

bool client_session::on(set_camera_cmd& c, std::optional<std::uint32_t>) {
  rig_.advance(clock::now());
  rig_.teleport(c.position, c.yaw, c.pitch);
  return true;
}

bool client_session::on(mode_cmd& m, std::optional<std::uint32_t>) {
  const move_mode was = rig_.mode();
  rig_.set_mode(m.fly ? move_mode::fly : move_mode::walk, clock::now());
  if (rig_.mode() != was) camera_changed();
  return true;
}

bool client_session::on(view_cmd& v, std::optional<std::uint32_t> seq) {
  if (auto over = over_view_limit("view", v.width, v.height)) {
    reply_error(error_kind::invalid_argument, *over, seq);
    return false;
  }
  if (auto refused = refuse_format(v)) {
    reply_error(error_kind::invalid_argument, *refused, seq);
    return false;
  }
  stream_.set_view(apply(stream_.view(), v), v.format.has_value());
  return true;
}

bool client_session::on(keyframe_cmd&, std::optional<std::uint32_t>) {
  stream_.keyframe_asked();
  return true;
}

bool client_session::on(handles_cmd& h, std::optional<std::uint32_t>) {
  if (h.kind != handles_) stream_.changed();
  handles_ = h.kind;
  return true;
}

bool client_session::on(hide_cmd& h, std::optional<std::uint32_t>) {
  if (h.ids != hidden_) stream_.changed();
  hidden_ = std::move(h.ids);
  return true;
}

std::vector<std::uint32_t> client_session::left_out(bool pick) const {
  std::vector<std::uint32_t> out;
  for (const std::string& id : hidden_)
    if (const std::uint32_t b = buffer_id(*scene_, id)) out.push_back(b);
  if (pick) out.insert(out.end(), scene_->frozen.begin(), scene_->frozen.end());
  return out;
}

bool client_session::on(ack_cmd& a, std::optional<std::uint32_t> seq) {
  const auto out = stream_.acked(a.frame, std::chrono::milliseconds(a.held_ms), clock::now());
  if (!out.error.empty()) {
    reply_error(error_kind::invalid_argument, out.error, seq);
    return false;
  }
  if (!out.format_change.empty()) spdlog::info("{}: frames now {}", client_id_, out.format_change);
  if (!out.report.empty()) link_.send_text(shared_text(out.report));
  if (out.replaced) state_.stats.frames_replaced.fetch_add(1);
  link_.frame_ready();
  maybe_render();
  return false;
}

bool client_session::on(select_cmd& s, std::optional<std::uint32_t> seq) {
  session_->select(client_id_, std::move(s.ids), seq);
  return false;
}

bool client_session::on(regenerate_link_cmd& g, std::optional<std::uint32_t> seq) {
  session_->regenerate_link(client_id_, g.role, seq);
  return false;
}

bool client_session::on(remove_participant_cmd& r, std::optional<std::uint32_t> seq) {
  session_->remove_participant(client_id_, std::move(r.id), seq);
  return false;
}

bool client_session::on(edit_cmd& e, std::optional<std::uint32_t> seq) {
  session_->edit(client_id_, std::move(e.op), seq);
  return false;
}

// Viewers may read the history too: it says no more than the applied
// messages they were sent.
bool client_session::on(history_cmd& h, std::optional<std::uint32_t> seq) {
  session_->history(client_id_, h.before, h.limit, seq);
  return false;
}

bool client_session::on(lock_cmd& l, std::optional<std::uint32_t> seq) {
  session_->lock(client_id_, std::move(l.ids), seq);
  return false;
}

bool client_session::on(unlock_cmd& u, std::optional<std::uint32_t>) {
  session_->unlock(client_id_, std::move(u.ids));
  return false;
}

bool client_session::on(hello_cmd& h, std::optional<std::uint32_t> seq) {
  if (phase_ != phase::before_hello) {
    reply_error(error_kind::invalid_argument, "hello: already joined", seq);
    return false;
  }
  auto session = state_.find_session(h.session);
  if (!session && state_.open_shared_session) {
    // Fleet mode: the session is read from Redis off the I/O threads; the
    // hello goes on here once it is open (or known not to be).
    phase_ = phase::joining;
    const std::string name = h.session;
    state_.open_shared_session(name, [self = link_.self(), this, strand = strand_, h = std::move(h),
                                      seq](std::shared_ptr<level_session> opened) mutable {
      asio::post(strand,
                 [self = std::move(self), this, h = std::move(h), seq, opened = std::move(opened)]() mutable {
                   phase_ = phase::before_hello;
                   if (!closed_) join_session(std::move(opened), h, seq);
                 });
    });
    return false;
  }
  join_session(std::move(session), h, seq);
  return false;
}

void client_session::join_session(std::shared_ptr<level_session> session, hello_cmd& h,
                                  std::optional<std::uint32_t> seq) {
  if (!session) {
    reply_error(error_kind::not_found, "hello.session: no session \"" + h.session + "\"", seq);
    return;
  }
  const auto role = session->tokens().role_for(h.token);
  if (!role) {
    spdlog::info("ws: refused a hello with a wrong token");
    end(end_code::unauthorized, error_kind::unauthorized, "hello.token: not a valid token", seq);
    return;
  }
  if (auto over = over_view_limit("hello", h.width, h.height)) {
    reply_error(error_kind::invalid_argument, *over, seq);
    return;
  }
  stream_.start(h.width, h.height, h.takes_h264 && state_.video, h.frame_header >= 2);
  role_ = *role;
  phase_ = phase::joining;
  session_ = std::move(session);
  session_->join({std::move(h.name), role_, link_.self(), std::move(h.resume)}, seq,
                 [self = link_.self(), this, strand = strand_](level_session::joined j) mutable {
                   asio::post(strand, [self = std::move(self), this, j = std::move(j)]() mutable {
                     on_joined(std::move(j));
                   });
                 });
}

void client_session::on_joined(level_session::joined j) {
  if (!j.refused.empty()) {
    phase_ = phase::before_hello;
    return end(end_code::full, error_kind::full, std::move(j.refused), std::nullopt);
  }
  if (closed_) return session_->leave(j.client_id, j.connection);
  phase_ = phase::joined;
  client_id_ = std::move(j.client_id);
  connection_ = j.connection;
  link_.send_text(std::move(j.welcome));
  const auto now = clock::now();
  rig_ = camera_rig(j.camera, now);
  rig_.set_mode(j.flying ? move_mode::fly : move_mode::walk, now);
  scene_ = std::move(j.scene);
  rig_.attach(scene_->collision, now);
  if (rig_.camera() != j.camera) camera_changed();
  stream_.changed();
  std::vector<client_message> early = std::move(early_);
  early_.clear();
  for (client_message& m : early) handle(std::move(m));
  maybe_render();
}

void client_session::on_scene(std::shared_ptr<const scene_snapshot> scene) {
  if (closed_ || phase_ != phase::joined) return;
  // A new level (load_level): start at its spawn.
  const bool new_level = scene_ && scene->level_generation != scene_->level_generation;
  scene_ = std::move(scene);
  const auto now = clock::now();
  rig_.attach(scene_->collision, now);
  if (new_level) {
    const level::camera_doc& spawn = scene_->spawn;
    rig_.teleport(spawn.position, spawn.yaw, spawn.pitch);
    camera_changed();
  } else if (scene_->collision && scene_->collision->revision() != settled_revision_ && rig_.settle(now)) {
    // A model moved, scaled or added onto this camera pushed it out.
    camera_changed();
  }
  if (scene_->collision) settled_revision_ = scene_->collision->revision();
  stream_.changed();
  maybe_render();
}

void client_session::on_closed() {
  if (closed_ && phase_ != phase::joined) return;
  closed_ = true;
  wake_timer_.cancel();
  if (phase_ == phase::joined) {
    phase_ = phase::left;
    session_->leave(client_id_, connection_);
  }
}

void client_session::reply_error(error_kind kind, std::string message, std::optional<std::uint32_t> seq) {
  link_.send_text(shared_text(error_message(kind, message, seq)));
}

void client_session::end(end_code code, error_kind kind, std::string message,
                         std::optional<std::uint32_t> seq) {
  reply_error(kind, std::move(message), seq);
  closed_ = true;
  link_.close(code);
}

std::optional<std::string> client_session::over_view_limit(std::string_view type, std::optional<int> width,
                                                           std::optional<int> height) const {
  const auto over = [&](const char* field, int value, int limit, const char* option) {
    return std::string(type) + "." + field + ": " + std::to_string(value) + " is over the limit of " +
           std::to_string(limit) + " (the server's " + option + ")";
  };
  if (width && *width > state_.max_view_width)
    return over("width", *width, state_.max_view_width, "--max-view-width");
  if (height && *height > state_.max_view_height)
    return over("height", *height, state_.max_view_height, "--max-view-height");
  return std::nullopt;
}

std::optional<std::string> client_session::refuse_format(const view_cmd& v) const {
  if (v.format != frame_format::h264 || stream_.takes_video()) return std::nullopt;
  return state_.video ? "view.format: h264 needs \"h264\" in hello.formats"
                      : "view.format: this server sends no video (--no-video)";
}

void client_session::camera_changed() {
  stream_.changed();
  session_->update_camera(client_id_, rig_.camera(), rig_.mode() == move_mode::fly);
}

void client_session::maybe_render() {
  if (phase_ != phase::joined || closed_) return;
  const auto now = clock::now();
  if (rig_.advance(now)) camera_changed();
  // While keys are held the camera keeps moving: come back every frame period.
  if (rig_.moving()) schedule_wake(now + stream_.frame_period());
  const client_stream::decision d = stream_.next(now);
  if (d.wake) schedule_wake(*d.wake);
  if (d.next != client_stream::step::wait) start_render(now, d.next == client_stream::step::refresh);
}

void client_session::start_render(clock::time_point now, bool refresh) {
  const stream_frame f = stream_.begin_frame(now, to_render_camera(rig_.camera()), refresh);
  frame_job job{.scene = scene_of(scene_),
                .camera = f.shown.camera,
                .view = f.shown.view,
                .seq = last_input_seq_,
                .video = f.video,
                .keyframe = f.keyframe,
                .bitrate_kbps = f.bitrate_kbps,
                .header_camera = f.header_camera};
  // Everyone's selection, in their colour, and everyone else's avatar.
  for (const auto& s : scene_->selections) job.outlines.push_back(s.mark);
  // One standing where this camera is (everyone starts at the spawn) would
  // fill the view from inside: avatars that close are left out.
  for (const auto& a : scene_->avatars) {
    const render::camera cam = to_render_camera(a.camera);
    if (a.client_id == client_id_ || glm::distance(cam.position, job.camera.position) < min_avatar_distance)
      continue;
    job.avatars.push_back({cam, a.color.r, a.color.g, a.color.b});
  }
  job.left_out = left_out(false);
  add_overlay(job);
  state_.renderer->submit(
      std::move(job), [self = link_.self(), this, strand = strand_](frame_result r) mutable {
        asio::post(strand,
                   [self = std::move(self), this, r = std::move(r)]() mutable { on_rendered(std::move(r)); });
      });
}

void client_session::on_rendered(frame_result r) {
  if (closed_) return;
  if (!r.message) spdlog::warn("{}: a frame failed: {}", client_id_, r.error);
  const auto out = stream_.rendered(clock::now(), std::move(r.message));
  if (out.replaced) state_.stats.frames_replaced.fetch_add(1);
  if (out.ready) link_.frame_ready();
  maybe_render();
}

std::shared_ptr<std::vector<std::uint8_t>> client_session::take_frame() {
  return stream_.take_frame(clock::now());
}

void client_session::frame_written() {
  stream_.frame_written();
  maybe_render();
}

void client_session::schedule_wake(clock::time_point at) {
  if (wake_armed_ && wake_at_ <= at) return;
  wake_armed_ = true;
  wake_at_ = at;
  wake_timer_.expires_at(at);
  wake_timer_.async_wait([self = link_.self(), this](boost::system::error_code ec) {
    if (ec) return;
    wake_armed_ = false;
    maybe_render();
  });
}

bool client_session::on(pick_cmd& p, std::optional<std::uint32_t> seq) {
  const auto& sent = stream_.sent_view();
  if (!sent) {
    json::object out{{"type", "picked"}, {"object", nullptr}, {"position", nullptr}};
    set_re(out, seq);
    link_.send_text(shared_text(json::serialize(out)));
    return false;
  }
  const view_settings& v = sent->view;
  if (p.x >= v.width || p.y >= v.height) {
    reply_error(error_kind::invalid_argument,
                "pick: (x, y) must lie in the last frame, " + std::to_string(v.width) + "x" +
                    std::to_string(v.height),
                seq);
    return false;
  }
  if (picking_) {
    reply_error(error_kind::rate_limited, "pick: one pick at a time", seq);
    return false;
  }
  picking_ = true;
  frame_job job{.scene = scene_of(scene_),
                .camera = sent->camera,
                .view = v,
                .pick = std::pair{p.x, p.y},
                .left_out = left_out(true)};
  add_overlay(job);
  state_.renderer->submit(std::move(job), [self = link_.self(), this, strand = strand_, snap = scene_,
                                           seq](frame_result r) mutable {
    asio::post(strand, [self = std::move(self), this, snap = std::move(snap), r = std::move(r), seq] {
      on_picked(r, *snap, seq);
    });
  });
  return false;
}

void client_session::add_overlay(frame_job& job) const {
  if (handles_ == render::handle_kind::none || role_ == participant_role::viewer) return;
  const render::scene& s = scene_->scene;
  for (std::size_t i = 0; i < s.lights.size(); ++i) {
    const std::uint32_t id = render::light_id_bit | std::uint32_t(i + 1);
    if (std::find(job.left_out.begin(), job.left_out.end(), id) != job.left_out.end()) continue;
    const glm::vec3 c = glm::clamp(s.lights[i].color, 0.0f, 1.0f) * 255.0f + 0.5f;
    job.lights.push_back(
        {glm::dvec3(s.lights[i].position), std::uint8_t(c.r), std::uint8_t(c.g), std::uint8_t(c.b), id});
  }
  job.handles = handles_of(*scene_);
}

render::handle_set client_session::handles_of(const scene_snapshot& snap) const {
  if (handles_ == render::handle_kind::none || role_ == participant_role::viewer) return {};
  std::vector<std::uint32_t> ids;
  for (const auto& sel : snap.selections)
    if (sel.client_id == client_id_) ids.push_back(sel.mark.id);
  return level::handles_around(snap.scene, ids, handles_);
}

void client_session::on_picked(const frame_result& r, const scene_snapshot& scene,
                               std::optional<std::uint32_t> seq) {
  picking_ = false;
  if (closed_) return;
  json::object out{{"type", "picked"}};
  set_re(out, seq);
  out["object"] = nullptr;
  out["position"] = nullptr;
  if (r.picked) {
    out["object"] = picked_object(*r.picked, scene, handles_of(scene));
    if (const auto& pos = r.picked->position) out["position"] = json_vec3(*pos);
  }
  link_.send_text(shared_text(json::serialize(out)));
}

}  // namespace roomcast::server
