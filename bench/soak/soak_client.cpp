#include "bench/soak/soak_client.hpp"

#include <cmath>

#include "bench/support/bench_support.hpp"

namespace roomcast::bench::soak {

namespace json = boost::json;
using namespace std::chrono_literals;

namespace {

constexpr double pi = 3.14159265358979323846;

double wrap(double degrees) {
  while (degrees > 180) degrees -= 360;
  while (degrees < -180) degrees += 360;
  return degrees;
}

const char* role_name(client_role role) {
  return role == client_role::editor ? "editor" : "walker";
}

}  // namespace

soak_client::soak_client(boost::asio::io_context& ioc, const soak_config& cfg, soak_phase& phase,
                         client_role role, int index, bool editor_token)
    : ws_client(ioc, cfg, !editor_token,
                std::string("soak-") + role_name(role) + "-" + std::to_string(index)),
      cfg_(cfg),
      phase_(phase),
      role_(role),
      index_(index),
      editor_token_(editor_token),
      rng_(cfg.seed * 7919u + unsigned(index) * 104729u + (role == client_role::editor ? 1u : 0u)) {}

std::string soak_client::name() const {
  return role_name(role_) + (" " + std::to_string(index_));
}

void soak_client::go() {
  if (closing() || finished()) return;
  if (role_ == client_role::editor) {
    next_edit_ = clock_type::now();
    arm_edit_timer();
  } else {
    next_change_ = clock_type::now();
    arm_walk_timer(0ms);
  }
}

void soak_client::halt() {
  halted_ = true;
  stop_timer();
  if (role_ == client_role::walker && !closing() && !finished() && open()) {
    held_.clear();
    send_keys();
  }
}

void soak_client::set_level(const level_box& box, const level_assets& assets) {
  box_ = box;
  edits_.set_level(box, assets);
}

// ---------------------------------------------------------------------------------
// What arrives.

void soak_client::on_frame(const server::frame_header& h, std::size_t size, clock_type::time_point now) {
  if (!phase_.measuring) return;
  stats_.frames.add(h, size);
  const auto second = std::size_t(std::max(0.0, seconds_between(phase_.start, now)));
  if (stats_.frames_by_second.size() <= second) stats_.frames_by_second.resize(second + 1);
  ++stats_.frames_by_second[second];
}

void soak_client::on_message(const std::string& type, const json::object& o, std::string_view text,
                             clock_type::time_point) {
  if (type == "applied") return on_applied(o);
  if (type == "error") return on_error(o, text);
  if (type == "presence") return on_presence(o);
}

void soak_client::on_welcome(const json::object& o, clock_type::time_point) {
  client_id_ = json_string(o, "client_id");
  if (const auto n = json_number(o.if_contains("op_seq"))) {
    stats_.welcome_op_seq = std::uint64_t(*n);
    stats_.last_op_seq = std::uint64_t(*n);
  } else {
    problem("welcome without op_seq");
  }
  if (const auto* s = o.if_contains("scene"); s && s->is_object()) scene_ = s->as_object();
  if (const auto* cam = o.if_contains("camera"); cam && cam->is_object()) read_camera(cam->as_object());
}

void soak_client::on_applied(const json::object& o) {
  const auto n = json_number(o.if_contains("op_seq"));
  if (!n) return problem("applied without op_seq");
  const auto op_seq = std::uint64_t(*n);
  if (op_seq != stats_.last_op_seq + 1) {
    ++stats_.gaps;
    note("op_seq " + std::to_string(op_seq) + " after " + std::to_string(stats_.last_op_seq));
  }
  stats_.last_op_seq = op_seq;
  ++stats_.ops_seen;
  const std::string by = json_string(o, "by");
  ++stats_.ops_by_editor[by];
  if (role_ != client_role::editor || by != client_id_) return;
  const auto re = json_number(o.if_contains("re"));
  const auto* op = o.if_contains("op");
  if (op && op->is_object()) edits_.track_own(op->as_object());
  if (!re || !answer(std::uint32_t(*re))) {
    ++stats_.stray_answers;
    note("applied of my op with re " + (re ? std::to_string(std::uint32_t(*re)) : std::string("absent")) +
         ", which is not outstanding");
    return;
  }
  ++stats_.confirmed;
}

void soak_client::on_error(const json::object& o, std::string_view text) {
  const std::string code = json_string(o, "code");
  const auto re = json_number(o.if_contains("re"));
  ++stats_.errors[code];
  // What a refusal answers, if it answers an edit of this client.
  std::optional<std::string> op;
  if (re) {
    const auto it = outstanding_.find(std::uint32_t(*re));
    if (it != outstanding_.end()) op = it->second;
    if (op) answer(std::uint32_t(*re));
  }
  // A refused undo or redo is normal with several editors: someone else changed
  // the object since (conflict), or there was nothing to undo (invalid_argument).
  const bool undo = op && (*op == "undo" || *op == "redo");
  if (undo && (code == "conflict" || code == "invalid_argument")) {
    ++stats_.refusals[code];
    return;
  }
  ++stats_.unexpected_errors;
  note("server error" + (op ? " on " + *op : std::string()) + ": " + std::string(text.substr(0, 240)));
}

// Where this client is, from presence (at most 10 a second while cameras move).
void soak_client::on_presence(const json::object& o) {
  const auto* list = o.if_contains("participants");
  if (!list || !list->is_array()) return;
  for (const auto& p : list->as_array()) {
    if (!p.is_object() || json_string(p.as_object(), "id") != client_id_) continue;
    if (const auto* cam = p.as_object().if_contains("camera"); cam && cam->is_object())
      read_camera(cam->as_object());
  }
}

void soak_client::read_camera(const json::object& cam) {
  const auto pos = json_vec3(cam.if_contains("position"));
  const auto yaw = json_number(cam.if_contains("yaw"));
  if (!pos || !yaw) return;
  x_ = (*pos)[0];
  z_ = (*pos)[2];
  yaw_ = *yaw;
  have_position_ = true;
}

// ---------------------------------------------------------------------------------
// Walking.

void soak_client::arm_walk_timer(std::chrono::milliseconds after) {
  arm_timer(clock_type::now() + after, [this] { on_walk_tick(); });
}

// Every 50 ms: pick what to do next when the last thing is done, send the held
// keys when they change and every 250 ms (as the page does), and move the mouse
// while looking about.
void soak_client::on_walk_tick() {
  if (closing() || finished() || halted_) return;
  const auto now = clock_type::now();
  steer(now);
  if (now >= next_change_) choose_gait(now);
  std::set<std::string> want = keys_of_gait();
  if (want != held_ || (!held_.empty() && now - last_keys_ >= 250ms)) {
    held_ = std::move(want);
    send_keys();
  }
  if (gait_ == gait::look) send_look();
  arm_walk_timer(50ms);
}

// Outside the box and not heading back: turn toward the middle, then walk on.
void soak_client::steer(clock_type::time_point now) {
  if (have_position_ && !box_.contains(x_, z_) && gait_ != gait::steer &&
      std::abs(wrap(yaw_to_middle() - yaw_)) > 30) {
    gait_ = gait::steer;
    ++stats_.steered_back;
    next_change_ = now + 6s;  // gives up after a while; it will try again
  }
  if (gait_ != gait::steer) return;
  const double off = wrap(yaw_to_middle() - yaw_);
  if (std::abs(off) < 15 || now >= next_change_) {
    gait_ = gait::walk;
    next_change_ = now + lasting(2, 5);
  } else {
    turn_left_ = off > 0;
  }
}

std::set<std::string> soak_client::keys_of_gait() const {
  std::set<std::string> want{"KeyW"};
  switch (gait_) {
    case gait::walk:
    case gait::look:
      break;
    case gait::run:
      want.insert("ShiftLeft");
      break;
    case gait::turn:
    case gait::steer:
      want.insert(turn_left_ ? "KeyJ" : "KeyL");
      break;
    case gait::pause:
      want.clear();
      break;
  }
  return want;
}

clock_type::duration soak_client::lasting(double lo, double hi) {
  std::uniform_real_distribution<double> u(lo, hi);
  return seconds_of(u(rng_));
}

void soak_client::choose_gait(clock_type::time_point now) {
  std::uniform_real_distribution<double> u(0, 1);
  const double r = u(rng_);
  if (gait_ != gait::walk) {
    gait_ = gait::walk;  // after anything else, walk on for a while
    next_change_ = now + lasting(1.5, 5);
  } else if (r < 0.45) {
    gait_ = gait::turn;
    turn_left_ = u(rng_) < 0.5;
    next_change_ = now + lasting(0.3, 1.2);
  } else if (r < 0.70) {
    gait_ = gait::look;
    look_rate_ = (u(rng_) < 0.5 ? -1 : 1) * (1.0 + 3.0 * u(rng_));  // degrees every 50 ms
    next_change_ = now + lasting(0.5, 1.5);
  } else if (r < 0.85) {
    gait_ = gait::run;
    next_change_ = now + lasting(1, 3);
  } else {
    gait_ = gait::pause;
    next_change_ = now + lasting(0.5, 2);
  }
}

void soak_client::send_look() {
  std::uniform_real_distribution<double> jitter(-0.5, 0.5);
  ++seq_;
  ++stats_.inputs_sent;
  json::object look{
      {"type", "look"}, {"dyaw", look_rate_ + jitter(rng_)}, {"dpitch", jitter(rng_) * 0.4}, {"seq", seq_}};
  send(json::serialize(look));
}

void soak_client::send_keys() {
  json::array down;
  for (const auto& k : held_) down.emplace_back(k);
  ++seq_;
  ++stats_.inputs_sent;
  json::object keys{{"type", "keys"}, {"down", std::move(down)}, {"seq", seq_}};
  send(json::serialize(keys));
  last_keys_ = clock_type::now();
}

double soak_client::yaw_to_middle() const {
  return std::atan2(-(box_.cx() - x_), -(box_.cz() - z_)) * 180 / pi;
}

// ---------------------------------------------------------------------------------
// Editing.

void soak_client::arm_edit_timer() {
  arm_timer(next_edit_, [this] { on_edit_timer(); });
}

// One edit, then the next after a random pause of 0.5..1.5 times the mean gap.
void soak_client::on_edit_timer() {
  if (closing() || finished() || halted_) return;
  send_edit(edits_.choose(undos_in_flight_ == 0));
  std::uniform_real_distribution<double> u(0.5, 1.5);
  const auto now = clock_type::now();
  next_edit_ += seconds_of(u(rng_) / cfg_.edit_rate);
  if (next_edit_ < now) next_edit_ = now;  // a late timer does not bunch edits up
  arm_edit_timer();
}

void soak_client::send_edit(json::object op) {
  const std::string name = json_string(op, "op");
  ++seq_;
  op["type"] = "edit";
  op["seq"] = seq_;
  outstanding_[seq_] = name;
  if (name == "undo" || name == "redo") ++undos_in_flight_;
  ++stats_.edits_sent;
  ++stats_.sent_by_op[name];
  send(json::serialize(op));
}

bool soak_client::answer(std::uint32_t seq) {
  const auto it = outstanding_.find(seq);
  if (it == outstanding_.end()) return false;
  if (it->second == "undo" || it->second == "redo") --undos_in_flight_;
  outstanding_.erase(it);
  return true;
}

}  // namespace roomcast::bench::soak
