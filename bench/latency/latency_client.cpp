#include "bench/latency/latency_client.hpp"

#include <array>
#include <cmath>
#include <fstream>
#include <optional>

namespace roomcast::bench::latency {

namespace json = boost::json;

namespace {

constexpr double pi = 3.14159265358979323846;

struct camera_pose {
  double x = 0, y = 0, z = 0, yaw = 0, pitch = 0;
};

// The model `wanted`, or by default the first model that is not the level's shell:
// the shell (the default level's house) has pivot "origin" and sits around every
// camera, so moving it would not be "a model in view".
std::optional<model_place> find_model(const json::object& scene, const std::string& wanted) {
  const auto* models = scene.if_contains("models");
  if (!models || !models->is_array()) return std::nullopt;
  const json::object* chosen = nullptr;
  for (const auto& m : models->as_array()) {
    if (!m.is_object()) continue;
    const auto& o = m.as_object();
    const auto* id = o.if_contains("id");
    if (!id || !id->is_string()) continue;
    if (!wanted.empty()) {
      if (id->as_string() == wanted) chosen = &o;
    } else if (!chosen) {
      const auto* pivot = o.if_contains("pivot");
      if (!pivot || !pivot->is_string() || pivot->as_string() != "origin") chosen = &o;
    }
    if (chosen) break;
  }
  if (!chosen && wanted.empty() && !models->as_array().empty() && models->as_array()[0].is_object())
    chosen = &models->as_array()[0].as_object();
  if (!chosen) return std::nullopt;
  model_place place;
  place.id = json::value_to<std::string>(chosen->at("id"));
  const auto pos = json_vec3(chosen->if_contains("position"));
  if (pos) {
    place.x = (*pos)[0];
    place.y = (*pos)[1];
    place.z = (*pos)[2];
  }
  return place;
}

// Client `index` of `count` stands 3 m from the model on the side of the spawn (which
// is inside the level), turned 6 degrees about the model from its neighbours so that
// no one stands in another's avatar, eye 1.6 m above the model's base, looking at
// the point 0.6 m above the base. With forward = (-sin yaw, ., -cos yaw), a camera at
// angle a about the model (offset (sin a, cos a)) looks back at it with yaw = a.
camera_pose camera_facing(const model_place& m, const json::object& scene, int index, int count) {
  std::array<double, 3> spawn{0, 1.7, 4};
  if (const auto* sp = scene.if_contains("spawn"); sp && sp->is_object())
    if (auto p = json_vec3(sp->as_object().if_contains("position"))) spawn = *p;
  double dx = spawn[0] - m.x, dz = spawn[2] - m.z;
  if (std::hypot(dx, dz) < 1e-3) dx = 0, dz = 1;
  const double a = std::atan2(dx, dz) + (index - (count - 1) / 2.0) * 6.0 * pi / 180;
  constexpr double distance = 3, eye = 1.6, aim = 0.6;
  camera_pose c;
  c.x = m.x + distance * std::sin(a);
  c.z = m.z + distance * std::cos(a);
  c.y = m.y + eye;
  c.yaw = a * 180 / pi;
  c.pitch = std::atan2(aim - eye, distance) * 180 / pi;
  return c;
}

double ms_between(clock_type::time_point a, clock_type::time_point b) {
  return std::chrono::duration<double, std::milli>(b - a).count();
}

}  // namespace

latency_client::latency_client(boost::asio::io_context& ioc, const run_config& cfg, run_phase& phase,
                               int index, int count, edit_log* edits)
    : ws_client(ioc, cfg, edits && index > 0, edits && index > 0 ? "latency-bench-viewer" : "latency-bench"),
      cfg_(cfg),
      phase_(phase),
      rng_(unsigned(index) + 1),
      index_(index),
      count_(count),
      edits_(edits) {}

void latency_client::start_edits() {
  if (!is_editor() || closing() || finished()) return;
  edits_start_ = next_edit_ = clock_type::now();
  arm_edit_timer();
}

void latency_client::on_welcome(const json::object& welcome, clock_type::time_point) {
  if (edits_) return on_edit_welcome(welcome);
  if (!cfg_.mode.empty()) send(json::serialize(json::object{{"type", "mode"}, {"mode", cfg_.mode}}));
}

void latency_client::on_message(const std::string& type, const json::object& o, std::string_view text,
                                clock_type::time_point now) {
  if (type == "applied" && edits_) {
    on_applied(o, now);
  } else if (type == "picked" && edits_) {
    on_picked(o);
  } else if (type == "stream" && !cfg_.stream_log.empty()) {
    log_stream(text);
  } else if (type == "error") {
    ++stats_.server_errors;
    note("server error: " + std::string(text.substr(0, 200)));
  }
}

void latency_client::log_stream(std::string_view text) {
  const auto ms = std::chrono::duration_cast<std::chrono::milliseconds>(
      std::chrono::system_clock::now().time_since_epoch());
  std::ofstream(cfg_.stream_log, std::ios::app) << ms.count() << ' ' << text << '\n';
}

void latency_client::on_frame(const server::frame_header& h, std::size_t size, clock_type::time_point now) {
  if (phase_.measuring) stats_.frames.add(h, size);
  if (edits_) return on_edit_frame(h, now);
  if (frames_seen() == 1 && !closing()) return schedule_input();
  if (pending_ && h.seq >= seq_) {
    pending_ = false;
    if (cfg_.input == input_kind::press)
      send(std::string(R"({"type":"key","code":")") + (seq_ % 2 == 1 ? "KeyW" : "KeyS") +
           R"(","down":false})");
    if (phase_.measuring && sent_at_ >= phase_.measure_start) {
      stats_.latencies_ms.push_back(ms_between(sent_at_, now));
      stats_.answer_bytes.push_back(double(size));
    }
    if (!closing()) schedule_input();
  }
}

// Enough for a minute of 1080p JPEG at 60 fps; more is not kept (and said).
constexpr std::size_t max_kept_bytes = std::size_t(1) << 30;

void latency_client::on_image(const server::frame_header& h, std::span<const std::uint8_t> image) {
  if (cfg_.ssim_every <= 0 || index_ != 0) return;
  if (stats_.kept_bytes + image.size() > max_kept_bytes) {
    if (stats_.kept_bytes <= max_kept_bytes) note("--ssim: frames over 1 GiB are not kept");
    stats_.kept_bytes = max_kept_bytes + 1;
    return;
  }
  stats_.kept_bytes += image.size();
  stats_.kept.push_back({h, {image.begin(), image.end()}, phase_.measuring});
}

// ---------------------------------------------------------------------------------
// --scenario input.

// The next input goes out a random min_gap..gap ms after the frame that answered
// the last one, so inputs land at random points of the server's render cycle.
void latency_client::schedule_input() {
  if (cfg_.input == input_kind::none) return;
  std::uniform_int_distribution<int> dist(int(std::min(cfg_.min_gap, cfg_.gap).count()),
                                          int(cfg_.gap.count()));
  arm_timer(clock_type::now() + std::chrono::milliseconds(dist(rng_)), [this] { on_input_timer(); });
}

void latency_client::on_input_timer() {
  if (closing() || finished()) return;
  if (pending_) {
    if (phase_.measuring && sent_at_ >= phase_.measure_start) ++stats_.timeouts;
    pending_ = false;
  }
  send_input();
}

void latency_client::send_input() {
  ++seq_;
  const bool odd = seq_ % 2 == 1;
  switch (cfg_.input) {
    case input_kind::key:
      // Release the key held before, then hold the other: the camera keeps
      // turning, so the server keeps rendering as a held key makes it.
      if (seq_ > 1)
        send(std::string(R"({"type":"key","code":")") + (odd ? "KeyL" : "KeyJ") + R"(","down":false})");
      send(std::string(R"({"type":"key","code":")") + (odd ? "KeyJ" : "KeyL") + R"(","down":true,"seq":)" +
           std::to_string(seq_) + "}");
      break;
    case input_kind::keys:
      send(std::string(R"({"type":"keys","down":[")") + (odd ? "KeyJ" : "KeyL") + R"("],"seq":)" +
           std::to_string(seq_) + "}");
      break;
    case input_kind::press:
      send(std::string(R"({"type":"key","code":")") + (odd ? "KeyW" : "KeyS") + R"(","down":true,"seq":)" +
           std::to_string(seq_) + "}");
      break;
    case input_kind::none:
      return;
    case input_kind::look:
      send(std::string(R"({"type":"look","dyaw":)") + (odd ? "0.5" : "-0.5") + R"(,"dpitch":0,"seq":)" +
           std::to_string(seq_) + "}");
      break;
  }
  sent_at_ = clock_type::now();
  pending_ = true;
  // Unanswered by then, the input counts as a timeout and the next one goes out.
  arm_timer(sent_at_ + cfg_.input_timeout, [this] { on_input_timer(); });
}

// ---------------------------------------------------------------------------------
// --scenario edit.

// Every client finds the model in its welcome's scene and looks at it.
void latency_client::on_edit_welcome(const json::object& welcome) {
  const auto* scene = welcome.if_contains("scene");
  std::optional<model_place> m;
  if (scene && scene->is_object()) m = find_model(scene->as_object(), cfg_.model);
  if (!m) {
    fail(cfg_.model.empty() ? "the welcome's scene has no model to move"
                            : "the welcome's scene has no model \"" + cfg_.model + "\"");
    return close();
  }
  model_ = *m;
  if (is_editor()) {
    edits_->editor_id = json_string(welcome, "client_id");
    edits_->model_id = model_.id;
  }
  const camera_pose c = camera_facing(model_, scene->as_object(), index_, count_);
  camera_seq_ = ++seq_;
  json::object cam{{"type", "set_camera"},
                   {"seq", camera_seq_},
                   {"position", json::array{c.x, c.y, c.z}},
                   {"yaw", c.yaw},
                   {"pitch", c.pitch}};
  send(json::serialize(cam));
}

void latency_client::on_picked(const json::object& o) {
  picked_ = true;
  const auto* obj = o.if_contains("object");
  const auto* id = obj && obj->is_object() ? obj->as_object().if_contains("id") : nullptr;
  if (!id || !id->is_string() || id->as_string() != model_.id)
    note("the centre of the view shows " + (obj ? json::serialize(*obj) : std::string("nothing")) +
         ", not model " + model_.id + ": it may be hidden");
}

// A viewer notes when each of the editor's edits reached it; its next frames
// turn that into samples. The editor counts its own.
void latency_client::on_applied(const json::object& o, clock_type::time_point now) {
  const auto* by = o.if_contains("by");
  const auto re = json_number(o.if_contains("re"));
  if (!by || !by->is_string() || by->as_string() != edits_->editor_id || !re) return;
  if (phase_.measuring) ++stats_.applied;
  if (is_viewer()) waiting_.push_back({std::uint32_t(*re), now, false});
}

void latency_client::on_edit_frame(const server::frame_header& h, clock_type::time_point now) {
  if (closing()) return;
  if (!camera_seen_ && h.seq >= camera_seq_ && camera_seq_ > 0) {
    // The first frame from this client's camera: check what its centre shows.
    camera_seen_ = true;
    json::object pick{{"type", "pick"}, {"seq", ++seq_}, {"x", cfg_.width / 2}, {"y", cfg_.height / 2}};
    send(json::serialize(pick));
  }
  // The frame began rendering at most render + encode before it arrived (the rest
  // of its road, the send slot and the socket, is unknown here and counted as 0).
  const auto began = now - std::chrono::microseconds(std::uint64_t(h.render_us) + h.encode_us);
  for (auto& w : waiting_)
    if (!w.first_seen) {
      w.first_seen = true;
      record(stats_.first_ms, w.seq, now);
    }
  while (!waiting_.empty() && began >= waiting_.front().applied_at) {
    record(stats_.fresh_ms, waiting_.front().seq, now);
    waiting_.pop_front();
  }
}

// One sample for edit `seq` if the editor sent it during the measured seconds.
void latency_client::record(std::vector<double>& samples, std::uint32_t seq, clock_type::time_point now) {
  if (seq >= edits_->sent.size()) return;
  const auto sent = edits_->sent[seq];
  if (sent == clock_type::time_point{} || !phase_.in_window(sent)) return;
  samples.push_back(ms_between(sent, now));
}

void latency_client::arm_edit_timer() {
  arm_timer(next_edit_, [this] { on_edit_timer(); });
}

// Moves the model along a circle of 0.25 m about where it stood, one turn in 2 s.
void latency_client::on_edit_timer() {
  if (closing() || finished() || !edits_->editing) return;
  const auto now = clock_type::now();
  const double turn = 2 * pi * seconds_between(edits_start_, now) / 2.0;
  constexpr double radius = 0.25;
  ++seq_;
  if (edits_->sent.size() <= seq_) edits_->sent.resize(seq_ + 1);
  edits_->sent[seq_] = now;
  if (phase_.measuring) ++stats_.edits_sent;
  json::object edit{{"type", "edit"},
                    {"seq", seq_},
                    {"op", "update_model"},
                    {"id", model_.id},
                    {"position", json::array{model_.x + radius * std::cos(turn), model_.y,
                                             model_.z + radius * std::sin(turn)}}};
  send(json::serialize(edit));
  // A fixed rate rather than a fixed pause; a late timer does not bunch edits up.
  next_edit_ += cfg_.edit_gap;
  if (next_edit_ < now) next_edit_ = now + cfg_.edit_gap;
  arm_edit_timer();
}

}  // namespace roomcast::bench::latency
