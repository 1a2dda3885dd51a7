#include "server/session/client_session.hpp"

#include <algorithm>
#include <cmath>
#include <utility>

#include <spdlog/spdlog.h>
#include <boost/asio/post.hpp>
#include <boost/json/serialize.hpp>
#include <glm/geometric.hpp>

#include "server/session/frame_header.hpp"
#include "server/session/messages.hpp"

namespace roomcast::server {
namespace {

namespace asio = boost::asio;
namespace json = boost::json;

// Messages that arrive between hello and welcome wait; beyond this many they are refused.
constexpr std::size_t max_early_messages = 64;

std::shared_ptr<const std::string> shared_text(std::string s) {
  return std::make_shared<const std::string>(std::move(s));
}

// Metres; see start_render.
constexpr float min_avatar_distance = 0.6f;

// A video view still this long (no camera, view or scene change) gets its
// picture again once as a keyframe at refresh_bitrate_factor times its
// size's bitrate: a low QP, so the still picture is sharp, then nothing
// until something changes.
constexpr std::chrono::milliseconds still_refresh_delay{300};
constexpr int refresh_bitrate_factor = 8;

// A view is rendered at half its size on a slow link (rate_control) only
// when the half is at least this large.
constexpr int min_halved_width = 320, min_halved_height = 180;

std::shared_ptr<const render::scene> scene_of(const std::shared_ptr<const scene_snapshot>& snap) {
  return {snap, &snap->scene};  // shares the snapshot's ownership
}

json::array json_dvec3(const glm::dvec3& v) {
  return json_vec3(level::vec3{v.x, v.y, v.z});
}

// What a pick found, as "picked" names it (docs/protocol.md "Picking"). A
// handle carries its centre and axes, so the page drags along what was drawn.
json::value picked_object(const pick_hit& hit, const scene_snapshot& scene, const render::handle_set& h) {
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
      view_(state.default_view),
      window_(state.max_unacked_frames, std::max(state.max_unacked_frames, state.max_send_window)),
      rate_(default_bitrate_kbps(view_.width, view_.height)),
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
  if (!(ack && window_.covers(ack->frame)) && !take_rate_token(m.seq)) return;
  if (!joined_ && !std::holds_alternative<hello_cmd>(m.cmd)) {
    if (!joining_) return reply_error(error_kind::not_joined, "the first message must be hello", m.seq);
    if (early_.size() >= max_early_messages)
      return reply_error(error_kind::rate_limited, "too many messages before welcome", m.seq);
    early_.push_back(std::move(m));
    return;
  }
  handle(std::move(m));
}

// A client may send messages_per_second on average and twice that in a
// burst; beyond, messages are dropped. One with a seq (an edit, a pick) is
// answered with rate_limited, so its sender knows it was not done; the rest
// (keys, look) are told of at most once a second.
bool client_session::take_rate_token(std::optional<std::uint32_t> seq) {
  const double rate = state_.messages_per_second, burst = 2 * rate;
  const auto now = clock::now();
  if (rate_tokens_ < 0) rate_tokens_ = burst;
  rate_tokens_ = std::min(burst, rate_tokens_ + rate * std::chrono::duration<double>(now - rate_at_).count());
  rate_at_ = now;
  if (rate_tokens_ >= 1) {
    rate_tokens_ -= 1;
    return true;
  }
  ++rate_dropped_;
  state_.stats.messages_rate_limited.fetch_add(1);
  if (seq || now - last_rate_reply_ >= std::chrono::seconds(1)) {
    last_rate_reply_ = now;
    reply_error(error_kind::rate_limited,
                "more than " + std::to_string(int(rate)) +
                    " messages a second: " + std::to_string(rate_dropped_) + " dropped so far",
                seq);
  }
  return false;
}

void client_session::handle(client_message&& m) {
  const auto now = clock::now();
  const level::camera_doc before = rig_.camera();
  command& c = m.cmd;
  const bool input = std::holds_alternative<key_cmd>(c) || std::holds_alternative<keys_cmd>(c) ||
                     std::holds_alternative<look_cmd>(c) || std::holds_alternative<set_camera_cmd>(c) ||
                     std::holds_alternative<view_cmd>(c) || std::holds_alternative<mode_cmd>(c);
  if (auto* h = std::get_if<hello_cmd>(&c)) {
    return do_hello(std::move(*h), m.seq);
  } else if (auto* k = std::get_if<key_cmd>(&c)) {
    rig_.key(k->code, k->down, now);
  } else if (auto* ks = std::get_if<keys_cmd>(&c)) {
    rig_.keys(ks->down, now);
  } else if (auto* l = std::get_if<look_cmd>(&c)) {
    rig_.advance(now);
    rig_.look(l->dyaw, l->dpitch);
  } else if (auto* sc = std::get_if<set_camera_cmd>(&c)) {
    rig_.advance(now);
    rig_.teleport(sc->position, sc->yaw, sc->pitch);
  } else if (auto* md = std::get_if<mode_cmd>(&c)) {
    const move_mode was = rig_.mode();
    rig_.set_mode(md->fly ? move_mode::fly : move_mode::walk, now);
    if (rig_.mode() != was) camera_changed();
  } else if (auto* v = std::get_if<view_cmd>(&c)) {
    if (auto over = over_view_limit("view", v->width, v->height))
      return reply_error(error_kind::invalid_argument, *over, m.seq);
    if (auto refused = refuse_format(*v)) return reply_error(error_kind::invalid_argument, *refused, m.seq);
    if (v->format) format_asked_ = true;
    const view_settings next = apply(view_, *v);
    if (next != view_) dirty_ = true;
    // A new size or a return to the stream starts it again from a keyframe.
    if (next.width != view_.width || next.height != view_.height || next.format != view_.format)
      keyframe_wanted_ = true;
    view_ = next;
  } else if (std::holds_alternative<keyframe_cmd>(c)) {
    if (is_video(view_)) {
      keyframe_wanted_ = true;
      dirty_ = true;
    }
  } else if (auto* a = std::get_if<ack_cmd>(&c)) {
    return on_ack(a->frame, std::chrono::milliseconds(a->held_ms), m.seq);
  } else if (auto* s = std::get_if<select_cmd>(&c)) {
    return session_->select(client_id_, std::move(s->ids), m.seq);
  } else if (auto* p = std::get_if<pick_cmd>(&c)) {
    return do_pick(*p, m.seq);
  } else if (auto* g = std::get_if<regenerate_link_cmd>(&c)) {
    if (role_ == participant_role::viewer)
      return reply_error(error_kind::forbidden, "regenerate_link: viewers cannot change links", m.seq);
    return session_->regenerate_link(client_id_, g->role, m.seq);
  } else if (auto* hc = std::get_if<handles_cmd>(&c)) {
    if (role_ == participant_role::viewer)
      return reply_error(error_kind::forbidden, "handles: viewers cannot edit", m.seq);
    if (hc->kind != handles_) dirty_ = true;
    handles_ = hc->kind;
  } else if (auto* e = std::get_if<edit_cmd>(&c)) {
    if (role_ == participant_role::viewer)
      return reply_error(error_kind::forbidden, "edit: viewers cannot edit", m.seq);
    return session_->edit(client_id_, std::move(e->op), m.seq);
  } else if (auto* l = std::get_if<lock_cmd>(&c)) {
    if (role_ == participant_role::viewer)
      return reply_error(error_kind::forbidden, "lock: viewers cannot edit", m.seq);
    return session_->lock(client_id_, std::move(l->ids), m.seq);
  } else if (auto* u = std::get_if<unlock_cmd>(&c)) {
    if (role_ == participant_role::viewer)
      return reply_error(error_kind::forbidden, "unlock: viewers cannot edit", m.seq);
    return session_->unlock(client_id_, std::move(u->ids));
  }
  if (input && m.seq) last_input_seq_ = *m.seq;
  if (rig_.camera() != before) camera_changed();
  maybe_render();
}

void client_session::do_hello(hello_cmd&& h, std::optional<std::uint32_t> seq) {
  if (joining_ || joined_) return reply_error(error_kind::invalid_argument, "hello: already joined", seq);
  auto session = state_.find_session(h.session);
  if (!session && state_.open_shared_session) session = state_.open_shared_session(h.session);
  if (!session)
    return reply_error(error_kind::not_found, "hello.session: no session \"" + h.session + "\"", seq);
  const auto role = session->tokens().role_for(h.token);
  if (!role) {
    spdlog::info("ws: refused a hello with a wrong token");
    return end(end_code::unauthorized, error_kind::unauthorized, "hello.token: not a valid token", seq);
  }
  if (auto over = over_view_limit("hello", h.width, h.height))
    return reply_error(error_kind::invalid_argument, *over, seq);
  if (h.width) view_.width = *h.width;
  if (h.height) view_.height = *h.height;
  // Video when the client decodes it and the server sends it; else JPEG.
  takes_h264_ = h.takes_h264 && state_.video;
  if (takes_h264_) view_.format = frame_format::h264;
  header_camera_ = h.frame_header >= 2;
  role_ = *role;
  joining_ = true;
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
    joining_ = false;
    return end(end_code::full, error_kind::full, std::move(j.refused), std::nullopt);
  }
  if (closed_) return session_->leave(j.client_id);
  joining_ = false;
  joined_ = true;
  client_id_ = std::move(j.client_id);
  link_.send_text(std::move(j.welcome));
  const auto now = clock::now();
  rig_ = camera_rig(j.camera, now);
  rig_.set_mode(j.flying ? move_mode::fly : move_mode::walk, now);
  scene_ = std::move(j.scene);
  rig_.attach(scene_->collision, now);
  if (rig_.camera() != j.camera) camera_changed();
  dirty_ = true;
  std::vector<client_message> early = std::move(early_);
  early_.clear();
  for (client_message& m : early) handle(std::move(m));
  maybe_render();
}

void client_session::on_scene(std::shared_ptr<const scene_snapshot> scene) {
  if (closed_ || !joined_) return;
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
  dirty_ = true;
  maybe_render();
}

void client_session::on_closed() {
  if (closed_ && !joined_) return;
  closed_ = true;
  wake_timer_.cancel();
  if (joined_) {
    joined_ = false;
    session_->leave(client_id_);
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
  if (v.format != frame_format::h264 || takes_h264_) return std::nullopt;
  return state_.video ? "view.format: h264 needs \"h264\" in hello.formats"
                      : "view.format: this server sends no video (--no-video)";
}

void client_session::camera_changed() {
  dirty_ = true;
  session_->update_camera(client_id_, rig_.camera(), rig_.mode() == move_mode::fly);
}

// Longer for video while the link carries less than its floor bitrate (rate_control).
client_session::clock::duration client_session::frame_period() const {
  return std::chrono::duration_cast<clock::duration>(std::chrono::duration<double>(1.0 / stream_fps()));
}

double client_session::stream_fps() const {
  return view_.max_fps * (is_video(view_) ? rate_.frame_rate_share() : 1.0);
}

// Starts a frame when the view changed, none is rendering, the client is not
// too far behind and max_fps allows; otherwise arranges to be called again.
void client_session::maybe_render() {
  if (!joined_ || closed_) return;
  const auto now = clock::now();
  window_.check_stall(now);
  if (rig_.advance(now)) camera_changed();
  // While keys are held the camera keeps moving: come back every frame period.
  if (rig_.moving()) schedule_wake(now + frame_period());
  if (rendering_) return;
  if (!dirty_) {
    // Still: the one sharper frame, once the window has room for it (an ack calls again).
    if (!pending_ && !behind() && !frame_in_write_ && refresh_due(now)) start_render(now, true);
    return;
  }
  // A frame already waits and cannot go yet: the client's send window is full
  // (an ack calls again), or its socket is still taking the previous frame
  // (frame_written calls again). Rendering more would only replace it, so a
  // client that stops reading costs no render time.
  // A video frame that waits is never replaced: the next is rendered once it is sent.
  if (pending_ && (behind() || frame_in_write_ || is_video(pending_view_.view))) return;
  const auto earliest = last_render_ + frame_period();
  if (now < earliest) return schedule_wake(earliest);
  start_render(now);
}

bool client_session::refresh_due(clock::time_point now) {
  if (!refresh_at_ || !is_video(view_)) return false;
  if (now < *refresh_at_) {
    schedule_wake(*refresh_at_);
    return false;
  }
  return true;
}

void client_session::start_render(clock::time_point now, bool refresh) {
  dirty_ = false;
  rendering_ = true;
  last_render_ = now;
  // A frame of a change owes a sharper one once the view stays still.
  refresh_at_ = refresh ? std::nullopt : std::optional(now + still_refresh_delay);
  frame_view v{to_render_camera(rig_.camera()), view_};
  frame_job job{scene_of(scene_), v.camera, v.view, last_input_seq_, std::nullopt, {}, {},
                nullptr,          false,    0,      header_camera_,  {},           {}};
  if (is_video(v.view)) {
    // H.264 pictures have an even width and height: an odd view loses a column or row.
    v.view.width &= ~1;
    v.view.height &= ~1;
    job.view = v.view;
    if (!video_) video_ = std::make_shared<video_stream>();
    job.video = video_;
    job.keyframe = std::exchange(keyframe_wanted_, false) || refresh;
    const int size_kbps = default_bitrate_kbps(v.view.width, v.view.height);
    rate_.set_max(size_kbps);
    rate_.allow_half_size(v.view.width >= min_halved_width * 2 && v.view.height >= min_halved_height * 2);
    job.bitrate_kbps = refresh ? size_kbps * refresh_bitrate_factor : rate_.bitrate_kbps();
    if (rate_.half_size()) {
      // Under half the floor: half the width and height (rate_control); the
      // page scales the picture to its view, and picks are in the frame's pixels.
      v.view.width = (v.view.width / 2) & ~1;
      v.view.height = (v.view.height / 2) & ~1;
      job.view = v.view;
      if (refresh) job.bitrate_kbps /= 4;
    }
  }
  // Everyone's selection, in their colour, and everyone else's avatar.
  for (const auto& s : scene_->selections) job.outlines.push_back(s.mark);
  // One standing where this camera is (everyone starts at the spawn) would
  // fill the view from inside: avatars that close are left out.
  for (const auto& a : scene_->avatars) {
    const render::camera cam = to_render_camera(a.camera);
    if (a.client_id == client_id_ || glm::distance(cam.position, v.camera.position) < min_avatar_distance)
      continue;
    job.avatars.push_back({cam, a.color.r, a.color.g, a.color.b});
  }
  add_overlay(job);
  state_.renderer->submit(std::move(job),
                          [self = link_.self(), this, strand = strand_, v](frame_result r) mutable {
                            asio::post(strand, [self = std::move(self), this, r = std::move(r), v]() mutable {
                              on_rendered(std::move(r), v);
                            });
                          });
}

void client_session::on_rendered(frame_result r, frame_view v) {
  rendering_ = false;
  const double took = std::chrono::duration<double>(clock::now() - last_render_).count();
  render_seconds_ = render_seconds_ == 0 ? took : render_seconds_ + (took - render_seconds_) / 8;
  if (closed_) return;
  if (!r.message) {
    spdlog::warn("{}: a frame failed: {}", client_id_, r.error);
    if (is_video(v.view)) keyframe_wanted_ = true;
  } else {
    if (pending_) state_.stats.frames_replaced.fetch_add(1);
    pending_ = std::move(r.message);
    pending_view_ = v;
    link_.frame_ready();
  }
  maybe_render();
}

std::shared_ptr<std::vector<std::uint8_t>> client_session::take_frame() {
  if (!pending_) return nullptr;
  if (behind()) {
    window_blocked_ = true;  // the link sets the pace; see rate_control
    return nullptr;
  }
  ++frames_sent_;
  window_.sent(frames_sent_, pending_->size(), clock::now());
  set_frame_number(*pending_, frames_sent_);
  sent_view_ = pending_view_;
  frame_in_write_ = true;
  return std::exchange(pending_, nullptr);
}

void client_session::frame_written() {
  frame_in_write_ = false;
  maybe_render();
}

void client_session::on_ack(std::uint32_t frame, std::chrono::milliseconds held,
                            std::optional<std::uint32_t> seq) {
  if (frame > frames_sent_)
    return reply_error(error_kind::invalid_argument,
                       "ack.frame: frame " + std::to_string(frame) + " was not sent", seq);
  const auto now = clock::now();
  window_.acked(frame, now, held);
  rate_.update(window_.recent_min_rtt_seconds(), window_.min_rtt_seconds(),
               window_.delivery_rate_bytes_per_second(), now, std::exchange(window_blocked_, false));
  pick_format(now);
  report_stream(now);
  // A frame that waited while the client was behind is stale once the view has
  // changed since it was rendered: the newest picture wins, so render afresh
  // rather than send the old one.
  if (pending_ && dirty_ && !rendering_ && !frame_in_write_ && !is_video(pending_view_.view)) {
    pending_.reset();
    state_.stats.frames_replaced.fetch_add(1);
  }
  link_.frame_ready();
  maybe_render();
}

void client_session::pick_format(clock::time_point now) {
  if (!takes_h264_ || format_asked_) return;
  const format_inputs in{window_.min_rtt_seconds(), window_.burst_rate_bytes_per_second(),
                         jpeg_bytes_per_second(view_.width, view_.height, view_.max_fps), render_seconds_,
                         std::chrono::duration<double>(frame_period()).count()};
  const frame_format was = view_.format;
  view_.format = format_pick_.update(in, now);
  if (view_.format == was) return;
  spdlog::info("{}: frames now {}", client_id_, format_pick_.why());
  // A return to video starts the stream again; the stream message says so at once.
  if (is_video(view_)) keyframe_wanted_ = true;
  dirty_ = true;
  last_report_ = {};
}

void client_session::report_stream(clock::time_point now) {
  if (now - last_report_ < std::chrono::seconds(1) || window_.min_rtt_seconds() <= 0) return;
  last_report_ = now;
  json::object out{{"type", "stream"},
                   {"format", is_video(view_)                     ? "h264"
                              : view_.format == frame_format::png ? "png"
                                                                  : "jpeg"},
                   {"window", window_.frames()},
                   {"rtt_ms", std::round(window_.smoothed_rtt_seconds() * 10000) / 10},
                   {"min_rtt_ms", std::round(window_.min_rtt_seconds() * 10000) / 10},
                   {"delivery_kbps", std::round(window_.delivery_rate_bytes_per_second() * 8 / 1000)}};
  if (is_video(view_)) {
    out["bitrate_kbps"] = rate_.bitrate_kbps();
    out["max_fps"] = std::round(stream_fps() * 10) / 10;
    // The frames' size: half the view's on a link under half the floor.
    if (sent_view_) out["size"] = json::array{sent_view_->view.width, sent_view_->view.height};
  }
  if (takes_h264_ && !format_asked_) out["format_why"] = format_pick_.why();
  link_.send_text(shared_text(json::serialize(out)));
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

void client_session::do_pick(const pick_cmd& p, std::optional<std::uint32_t> seq) {
  if (!sent_view_) {
    json::object out{{"type", "picked"}, {"object", nullptr}, {"position", nullptr}};
    set_re(out, seq);
    return link_.send_text(shared_text(json::serialize(out)));
  }
  const view_settings& v = sent_view_->view;
  if (p.x >= v.width || p.y >= v.height)
    return reply_error(error_kind::invalid_argument,
                       "pick: (x, y) must lie in the last frame, " + std::to_string(v.width) + "x" +
                           std::to_string(v.height),
                       seq);
  if (picking_) return reply_error(error_kind::rate_limited, "pick: one pick at a time", seq);
  picking_ = true;
  frame_job job{scene_of(scene_),
                sent_view_->camera,
                v,
                0,
                std::pair{p.x, p.y},
                {},
                {},
                nullptr,
                false,
                0,
                false,
                {},
                {}};
  add_overlay(job);
  state_.renderer->submit(std::move(job), [self = link_.self(), this, strand = strand_, snap = scene_,
                                           seq](frame_result r) mutable {
    asio::post(strand, [self = std::move(self), this, snap = std::move(snap), r = std::move(r), seq] {
      on_picked(r, *snap, seq);
    });
  });
}

void client_session::add_overlay(frame_job& job) const {
  if (handles_ == render::handle_kind::none || role_ == participant_role::viewer) return;
  const render::scene& s = scene_->scene;
  for (std::size_t i = 0; i < s.lights.size(); ++i) {
    const glm::vec3 c = glm::clamp(s.lights[i].color, 0.0f, 1.0f) * 255.0f + 0.5f;
    job.lights.push_back({glm::dvec3(s.lights[i].position), std::uint8_t(c.r), std::uint8_t(c.g),
                          std::uint8_t(c.b), render::light_id_bit | std::uint32_t(i + 1)});
  }
  job.handles = handles_of(*scene_);
}

render::handle_set client_session::handles_of(const scene_snapshot& snap) const {
  if (handles_ == render::handle_kind::none || role_ == participant_role::viewer) return {};
  std::vector<std::uint32_t> ids;
  for (const auto& sel : snap.selections)
    if (sel.client_id == client_id_) ids.push_back(sel.mark.id);
  return handles_around(snap.scene, ids, handles_);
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
