// roomcast-soak: many people in one session for a minute. A script-like tool, not a
// test: it starts the server, lets N walkers walk about and M editors edit at once,
// and reports the server's peak memory, the errors seen, the ops every client saw
// applied and every editor got confirmed, and every client's frames per second. It
// exits 1 when an invariant fails (a gap in a client's op_seq stream, clients that
// saw different ops, an edit left unanswered, an unexpected error or close, a server
// that died), 2 on bad arguments or a server that does not start.
//
// Walkers hold W and turn now and then (keys held for a while, or mouse looks), and
// turn back toward the middle of the level when they leave it, reading where they
// are from presence. Editors send random valid edits (models, lights, sprites of
// their own, the sun, the ambient light, undo, redo) at about --edit-rate a second.
// Every client acks every frame as it comes and keeps the stream of "applied". All
// clients share one thread and never decode a frame, so that the server has the
// CPU.

#include <unistd.h>

#include <algorithm>
#include <array>
#include <chrono>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <deque>
#include <fstream>
#include <functional>
#include <map>
#include <memory>
#include <optional>
#include <random>
#include <set>
#include <sstream>
#include <string>
#include <thread>
#include <tuple>
#include <vector>

#include <CLI/CLI.hpp>
#include <boost/asio.hpp>
#include <boost/beast/core.hpp>
#include <boost/beast/websocket.hpp>
#include <boost/json.hpp>

#include "bench_support.hpp"

#ifndef ROOMCAST_SOURCE_DIR
#define ROOMCAST_SOURCE_DIR "."
#endif

namespace roomcast::bench {
namespace {

namespace beast = boost::beast;
namespace websocket = beast::websocket;
namespace net = boost::asio;
namespace json = boost::json;
using tcp = net::ip::tcp;
using clock_type = std::chrono::steady_clock;
using namespace std::chrono_literals;

constexpr double pi = 3.14159265358979323846;

double seconds_between(clock_type::time_point a, clock_type::time_point b) {
  return std::chrono::duration<double>(b - a).count();
}

// ---------------------------------------------------------------------------------
// Options.

struct options {
  double seconds = 60;
  int walkers = 16;
  int editors = 4;
  std::string walker_role = "mixed";
  double edit_rate = 20;
  std::string size = "640x360";
  std::string format = "jpeg";
  int quality = 75;
  int max_fps = 60;
  unsigned seed = 1;
  std::string server;
  std::string levels = ROOMCAST_SOURCE_DIR "/levels";
  std::string level = "default";
  std::string web = ROOMCAST_SOURCE_DIR "/web";
  std::optional<int> server_threads;
  std::string server_log;
  std::string json_file;
};

// What every client of the soak shares; touched only on the one thread.
struct soak_phase {
  bool measuring = false;  // frames count
  clock_type::time_point start{};
  clock_type::time_point end{};
};

// The part of the level the walkers keep to and the editors put things in: the box
// of the level's lights, spawn and models other than the shell, less a margin.
struct level_box {
  double x0 = -5, x1 = 5, z0 = -5, z1 = 5;
  double cx() const { return (x0 + x1) / 2; }
  double cz() const { return (z0 + z1) / 2; }
  bool contains(double x, double z) const { return x >= x0 && x <= x1 && z >= z0 && z <= z1; }
};

level_box box_of(const json::object& scene) {
  bool any = false;
  level_box b{1e9, -1e9, 1e9, -1e9};
  auto take = [&](const json::value* pos) {
    const auto p = json_vec3(pos);
    if (!p) return;
    any = true;
    b.x0 = std::min(b.x0, (*p)[0]);
    b.x1 = std::max(b.x1, (*p)[0]);
    b.z0 = std::min(b.z0, (*p)[2]);
    b.z1 = std::max(b.z1, (*p)[2]);
  };
  for (const char* list : {"models", "lights", "sprites"})
    if (const auto* items = scene.if_contains(list); items && items->is_array())
      for (const auto& item : items->as_array()) {
        if (!item.is_object()) continue;
        const auto& o = item.as_object();
        if (json_string(o, "pivot") == "origin") continue;
        take(o.if_contains("position"));
      }
  if (const auto* sp = scene.if_contains("spawn"); sp && sp->is_object())
    take(sp->as_object().if_contains("position"));
  if (!any) return level_box{};
  // Not quite to the walls; a box too small to walk in gets some room.
  constexpr double margin = 0.5, least = 4;
  b.x0 += margin, b.x1 -= margin, b.z0 += margin, b.z1 -= margin;
  if (b.x1 - b.x0 < least) b.x0 = (b.x0 + b.x1 - least) / 2, b.x1 = b.x0 + least;
  if (b.z1 - b.z0 < least) b.z0 = (b.z0 + b.z1 - least) / 2, b.z1 = b.z0 + least;
  return b;
}

// The assets the level already uses, which are there to add more of.
struct level_assets {
  std::vector<std::string> models;    // OBJ paths of models that are not the shell
  std::vector<std::string> textures;  // sprite textures
};

level_assets assets_of(const json::object& scene) {
  level_assets a;
  auto collect = [&](const char* list, const char* field, std::vector<std::string>& out, bool skip_shell) {
    const auto* items = scene.if_contains(list);
    if (!items || !items->is_array()) return;
    for (const auto& item : items->as_array()) {
      if (!item.is_object()) continue;
      if (skip_shell && json_string(item.as_object(), "pivot") == "origin") continue;
      const std::string path = json_string(item.as_object(), field);
      if (!path.empty() && std::find(out.begin(), out.end(), path) == out.end()) out.push_back(path);
    }
  };
  collect("models", "asset", a.models, true);
  collect("sprites", "texture", a.textures, false);
  return a;
}

// ---------------------------------------------------------------------------------
// One client.

enum class client_role { walker, editor };

struct soak_config {
  endpoint where;
  int width = 640;
  int height = 360;
  std::string format = "jpeg";
  int quality = 75;
  int max_fps = 60;
  double edit_rate = 20;
  unsigned seed = 1;
};

struct client_stats {
  std::uint64_t frames = 0;  // while measuring
  std::uint64_t bytes = 0;
  std::uint64_t render_us = 0;
  std::uint64_t encode_us = 0;
  std::vector<std::uint32_t> frames_by_second;  // frames in each second of the soak
  // The stream of "applied": the op_seq of welcome, then every op_seq seen.
  std::optional<std::uint64_t> welcome_op_seq;
  std::uint64_t ops_seen = 0;
  std::uint64_t last_op_seq = 0;
  std::uint64_t gaps = 0;                              // op_seqs that were not the one before + 1
  std::map<std::string, std::uint64_t> ops_by_editor;  // "by" -> ops
  // Errors the server sent, by code; those an editor may get in normal use (a
  // refused undo or redo) are in `refusals` too, the others are unexpected.
  std::map<std::string, std::uint64_t> errors;
  std::map<std::string, std::uint64_t> refusals;
  std::uint64_t unexpected_errors = 0;
  // Editors.
  std::uint64_t edits_sent = 0;
  std::uint64_t confirmed = 0;
  std::map<std::string, std::uint64_t> sent_by_op;
  std::uint64_t unanswered = 0;     // at the end
  std::uint64_t stray_answers = 0;  // an "applied" of this editor for a seq not outstanding
  // Walkers.
  std::uint64_t inputs_sent = 0;
  std::uint64_t steered_back = 0;       // times it turned back toward the middle
  std::uint64_t protocol_problems = 0;  // frames or messages that break protocol v1
  std::vector<std::string> notes;       // protocol problems, gaps and unexpected errors, first few
};

// One WebSocket client of the soak, a walker or an editor, from connect to close;
// owned by run(), which outlives every operation of it.
class soak_client {
 public:
  soak_client(net::io_context& ioc, const soak_config& cfg, soak_phase& phase, client_role role, int index,
              bool editor_token)
      : resolver_(ioc),
        ws_(ioc),
        timer_(ioc),
        cfg_(cfg),
        phase_(phase),
        role_(role),
        index_(index),
        editor_token_(editor_token),
        rng_(cfg.seed * 7919u + unsigned(index) * 104729u + (role == client_role::editor ? 1u : 0u)) {}

  void start() {
    resolver_.async_resolve(
        cfg_.where.host, cfg_.where.port,
        [this](beast::error_code ec, tcp::resolver::results_type r) { on_resolve(ec, r); });
  }

  // Starts walking or editing, once every client is ready.
  void go() {
    if (closing_ || finished_) return;
    if (role_ == client_role::editor) {
      next_edit_ = clock_type::now();
      arm_edit_timer();
    } else {
      next_change_ = clock_type::now();
      arm_walk_timer(0ms);
    }
  }

  // Stops walking or editing: the keys are let go, no more edits go out.
  void halt() {
    halted_ = true;
    ++timer_generation_;
    timer_.cancel();
    if (role_ == client_role::walker && !closing_ && !finished_ && open_) {
      held_.clear();
      send_keys();
    }
  }

  void close() {
    closing_ = true;
    ++timer_generation_;
    timer_.cancel();
    if (!open_) return force_close();
    if (!writing_) do_close();
  }

  void force_close() {
    closing_ = true;
    timer_.cancel();
    resolver_.cancel();
    beast::get_lowest_layer(ws_).close();
  }

  bool ready() const { return joined_ && frames_seen_ > 0; }
  bool finished() const { return finished_; }
  // Every edit sent has had its answer.
  bool settled() const { return outstanding_.empty(); }
  const std::string& failure_text() const { return failure_; }
  const client_stats& stats() const { return stats_; }
  client_role role() const { return role_; }
  int index() const { return index_; }
  bool editor_token() const { return editor_token_; }
  const std::string& client_id() const { return client_id_; }
  const json::object& scene() const { return scene_; }
  std::string name() const {
    return (role_ == client_role::editor ? "editor " : "walker ") + std::to_string(index_);
  }

  // The end of the soak: edits still unanswered.
  void count_unanswered() { stats_.unanswered = outstanding_.size(); }

  void set_level(const level_box& box, const level_assets& assets) {
    box_ = box;
    assets_ = assets;
  }

 private:
  // --- connection -----------------------------------------------------------------

  void fail(beast::error_code ec, const char* what) {
    if (ec == net::error::operation_aborted || ec == websocket::error::closed) return;
    if (closing_) return;
    if (failure_.empty()) failure_ = std::string(what) + ": " + ec.message();
  }

  void on_dead() {
    finished_ = true;
    ++timer_generation_;
    timer_.cancel();
  }

  void note(std::string text) {
    if (stats_.notes.size() < 8) stats_.notes.push_back(std::move(text));
  }

  // Something the server sent that breaks protocol v1.
  void problem(std::string text) {
    ++stats_.protocol_problems;
    note(std::move(text));
  }

  void on_resolve(beast::error_code ec, tcp::resolver::results_type results) {
    if (ec) {
      on_dead();
      return fail(ec, "resolve");
    }
    beast::get_lowest_layer(ws_).expires_after(5s);
    beast::get_lowest_layer(ws_).async_connect(
        results, [this](beast::error_code ec2, tcp::endpoint ep) { on_connect(ec2, ep); });
  }

  void on_connect(beast::error_code ec, tcp::endpoint ep) {
    if (ec) {
      on_dead();
      return fail(ec, "connect");
    }
    beast::get_lowest_layer(ws_).socket().set_option(tcp::no_delay(true), ec);
    beast::get_lowest_layer(ws_).expires_never();
    ws_.set_option(websocket::stream_base::timeout::suggested(beast::role_type::client));
    ws_.set_option(websocket::stream_base::decorator(
        [](websocket::request_type& req) { req.set(beast::http::field::user_agent, "roomcast-soak"); }));
    ws_.read_message_max(64u << 20);
    ws_.text(true);
    host_header_ = cfg_.where.host + ":" + std::to_string(ep.port());
    ws_.async_handshake(host_header_, cfg_.where.path, [this](beast::error_code ec2) { on_handshake(ec2); });
  }

  void on_handshake(beast::error_code ec) {
    if (ec) {
      on_dead();
      return fail(ec, "handshake");
    }
    open_ = true;
    if (closing_) {
      do_read();
      return do_close();
    }
    json::object hello{{"type", "hello"},
                       {"protocol", 1},
                       {"session", cfg_.where.session},
                       {"token", editor_token_ ? cfg_.where.token : cfg_.where.viewer_token},
                       {"name", "soak-" + std::string(role_ == client_role::editor ? "editor-" : "walker-") +
                                    std::to_string(index_)},
                       {"width", cfg_.width},
                       {"height", cfg_.height}};
    send(json::serialize(hello));
    do_read();
  }

  void do_read() {
    ws_.async_read(buffer_, [this](beast::error_code ec, std::size_t n) { on_read(ec, n); });
  }

  void on_read(beast::error_code ec, std::size_t) {
    if (ec) {
      on_dead();
      if (ec == websocket::error::closed && !closing_ && failure_.empty())
        failure_ =
            "the server closed the connection (code " + std::to_string(ws_.reason().code) +
            (ws_.reason().reason.empty()
                 ? ""
                 : ", \"" + std::string(ws_.reason().reason.data(), ws_.reason().reason.size()) + "\"") +
            ")";
      return fail(ec, "read");
    }
    const auto now = clock_type::now();
    if (ws_.got_binary())
      on_frame(static_cast<const unsigned char*>(buffer_.cdata().data()), buffer_.size(), now);
    else
      on_text(std::string_view(static_cast<const char*>(buffer_.cdata().data()), buffer_.size()));
    buffer_.consume(buffer_.size());
    do_read();
  }

  void send(std::string message) {
    if (closing_ && close_started_) return;
    queue_.push_back(std::move(message));
    if (!writing_) do_write();
  }

  void do_write() {
    writing_ = true;
    ws_.async_write(net::buffer(queue_.front()),
                    [this](beast::error_code ec, std::size_t n) { on_write(ec, n); });
  }

  void on_write(beast::error_code ec, std::size_t) {
    writing_ = false;
    if (ec) return fail(ec, "write");
    queue_.pop_front();
    if (!queue_.empty()) return do_write();
    if (closing_) do_close();
  }

  void do_close() {
    if (close_started_) return;
    close_started_ = true;
    ws_.async_close(websocket::close_code::normal, [this](beast::error_code ec) {
      if (ec) force_close();
    });
  }

  // --- what arrives -----------------------------------------------------------------

  void on_frame(const unsigned char* p, std::size_t size, clock_type::time_point now) {
    if (!joined_) problem("binary frame before welcome");
    const auto h = parse_frame_header(p, size);
    if (!h) return problem("binary message of " + std::to_string(size) + " bytes without an RCF1 header");
    checker_.check(*h, p + frame_header_size, size - frame_header_size, seq_, cfg_.width, cfg_.height,
                   cfg_.format, [this](std::string text) { problem(std::move(text)); });
    ++frames_seen_;
    if (!closing_) send(R"({"type":"ack","frame":)" + std::to_string(h->number) + "}");
    if (!phase_.measuring) return;
    ++stats_.frames;
    stats_.bytes += size;
    stats_.render_us += h->render_us;
    stats_.encode_us += h->encode_us;
    const auto second = std::size_t(std::max(0.0, seconds_between(phase_.start, now)));
    if (stats_.frames_by_second.size() <= second) stats_.frames_by_second.resize(second + 1);
    ++stats_.frames_by_second[second];
  }

  void on_text(std::string_view text) {
    beast::error_code ec;
    json::value v = json::parse(text, ec);
    if (ec || !v.is_object()) return problem("server sent a text message that is not a JSON object");
    const auto& o = v.as_object();
    const std::string type = json_string(o, "type");
    if (type.empty()) return problem("server message without a \"type\"");
    if (type == "welcome") return on_welcome(o);
    if (type == "applied") return on_applied(o);
    if (type == "error") return on_error(o, text);
    if (type == "presence") return on_presence(o);
  }

  void on_welcome(const json::object& o) {
    if (joined_) return problem("second welcome");
    joined_ = true;
    client_id_ = json_string(o, "client_id");
    const char* want_role = editor_token_ ? "editor" : "viewer";
    if (json_string(o, "role") != want_role)
      problem(std::string("welcome role is not \"") + want_role + "\"");
    if (const auto n = json_number(o.if_contains("op_seq"))) {
      stats_.welcome_op_seq = std::uint64_t(*n);
      stats_.last_op_seq = std::uint64_t(*n);
    } else {
      problem("welcome without op_seq");
    }
    if (const auto* s = o.if_contains("scene"); s && s->is_object()) scene_ = s->as_object();
    if (const auto* cam = o.if_contains("camera"); cam && cam->is_object()) read_camera(cam->as_object());
    json::object view{{"type", "view"},        {"width", cfg_.width},     {"height", cfg_.height},
                      {"format", cfg_.format}, {"quality", cfg_.quality}, {"max_fps", cfg_.max_fps}};
    send(json::serialize(view));
  }

  void on_applied(const json::object& o) {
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
    if (op && op->is_object()) track_own(op->as_object());
    if (!re || !answer(std::uint32_t(*re))) {
      ++stats_.stray_answers;
      note("applied of my op with re " + (re ? std::to_string(std::uint32_t(*re)) : std::string("absent")) +
           ", which is not outstanding");
      return;
    }
    ++stats_.confirmed;
  }

  void on_error(const json::object& o, std::string_view text) {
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
  void on_presence(const json::object& o) {
    const auto* list = o.if_contains("participants");
    if (!list || !list->is_array()) return;
    for (const auto& p : list->as_array()) {
      if (!p.is_object() || json_string(p.as_object(), "id") != client_id_) continue;
      if (const auto* cam = p.as_object().if_contains("camera"); cam && cam->is_object())
        read_camera(cam->as_object());
    }
  }

  void read_camera(const json::object& cam) {
    const auto pos = json_vec3(cam.if_contains("position"));
    const auto yaw = json_number(cam.if_contains("yaw"));
    if (!pos || !yaw) return;
    x_ = (*pos)[0];
    z_ = (*pos)[2];
    yaw_ = *yaw;
    have_position_ = true;
  }

  // --- walking ----------------------------------------------------------------------

  enum class gait { walk, turn, look, run, pause, steer };

  void arm_walk_timer(std::chrono::milliseconds after) {
    const std::uint64_t generation = ++timer_generation_;
    timer_.expires_after(after);
    timer_.async_wait([this, generation](beast::error_code ec) {
      if (!ec && generation == timer_generation_) on_walk_tick();
    });
  }

  // Every 50 ms: pick what to do next when the last thing is done, send the held
  // keys when they change and every 250 ms (as the page does), and move the mouse
  // while looking about.
  void on_walk_tick() {
    if (closing_ || finished_ || halted_) return;
    const auto now = clock_type::now();
    // Outside the box and not heading back: turn toward the middle, then walk on.
    if (have_position_ && !box_.contains(x_, z_) && gait_ != gait::steer &&
        std::abs(wrap(yaw_to_middle() - yaw_)) > 30) {
      gait_ = gait::steer;
      ++stats_.steered_back;
      next_change_ = now + 6s;  // gives up after a while; it will try again
    }
    if (gait_ == gait::steer) {
      const double off = wrap(yaw_to_middle() - yaw_);
      if (std::abs(off) < 15 || now >= next_change_) {
        gait_ = gait::walk;
        next_change_ = now + lasting(2, 5);
      } else {
        turn_left_ = off > 0;
      }
    }
    if (now >= next_change_) choose_gait(now);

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
    if (want != held_ || (!held_.empty() && now - last_keys_ >= 250ms)) {
      held_ = std::move(want);
      send_keys();
    }
    if (gait_ == gait::look) {
      std::uniform_real_distribution<double> jitter(-0.5, 0.5);
      ++seq_;
      ++stats_.inputs_sent;
      json::object look{{"type", "look"},
                        {"dyaw", look_rate_ + jitter(rng_)},
                        {"dpitch", jitter(rng_) * 0.4},
                        {"seq", seq_}};
      send(json::serialize(look));
    }
    arm_walk_timer(50ms);
  }

  // A random time of lo..hi seconds.
  clock_type::duration lasting(double lo, double hi) {
    std::uniform_real_distribution<double> u(lo, hi);
    return std::chrono::duration_cast<clock_type::duration>(std::chrono::duration<double>(u(rng_)));
  }

  void choose_gait(clock_type::time_point now) {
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

  void send_keys() {
    json::array down;
    for (const auto& k : held_) down.emplace_back(k);
    ++seq_;
    ++stats_.inputs_sent;
    json::object keys{{"type", "keys"}, {"down", std::move(down)}, {"seq", seq_}};
    send(json::serialize(keys));
    last_keys_ = clock_type::now();
  }

  // The yaw that looks at the middle of the box: forward is (-sin yaw, -cos yaw).
  double yaw_to_middle() const { return std::atan2(-(box_.cx() - x_), -(box_.cz() - z_)) * 180 / pi; }

  static double wrap(double degrees) {
    while (degrees > 180) degrees -= 360;
    while (degrees < -180) degrees += 360;
    return degrees;
  }

  // --- editing ----------------------------------------------------------------------

  void arm_edit_timer() {
    const std::uint64_t generation = ++timer_generation_;
    timer_.expires_at(next_edit_);
    timer_.async_wait([this, generation](beast::error_code ec) {
      if (!ec && generation == timer_generation_) on_edit_timer();
    });
  }

  // One edit, then the next after a random pause of 0.5..1.5 times the mean gap.
  void on_edit_timer() {
    if (closing_ || finished_ || halted_) return;
    send_edit(choose_edit());
    std::uniform_real_distribution<double> u(0.5, 1.5);
    const auto now = clock_type::now();
    next_edit_ += std::chrono::duration_cast<clock_type::duration>(
        std::chrono::duration<double>(u(rng_) / cfg_.edit_rate));
    if (next_edit_ < now) next_edit_ = now;  // a late timer does not bunch edits up
    arm_edit_timer();
  }

  void send_edit(json::object op) {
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

  // Marks edit `seq` answered; false if it was not outstanding.
  bool answer(std::uint32_t seq) {
    const auto it = outstanding_.find(seq);
    if (it == outstanding_.end()) return false;
    if (it->second == "undo" || it->second == "redo") --undos_in_flight_;
    outstanding_.erase(it);
    return true;
  }

  // The ids of this editor's own models, lights and sprites follow its applied
  // ops (an add, or an undo or redo that adds or removes); a remove takes the id
  // out as it is sent, so that nothing else is sent for it.
  void track_own(const json::object& op) {
    const std::string name = json_string(op, "op");
    const std::string id = json_string(op, "id");
    if (id.empty()) return;
    auto set_for = [&](const std::string& noun) -> std::vector<std::string>* {
      if (noun == "model") return &models_;
      if (noun == "light") return &lights_;
      if (noun == "sprite") return &sprites_;
      return nullptr;
    };
    const auto underscore = name.find('_');
    if (underscore == std::string::npos) return;
    auto* own = set_for(name.substr(underscore + 1));
    if (!own) return;
    const std::string verb = name.substr(0, underscore);
    const auto at = std::find(own->begin(), own->end(), id);
    if (verb == "add" && at == own->end()) own->push_back(id);
    if (verb == "remove" && at != own->end()) own->erase(at);
  }

  // Takes a random own id out of `own` (for a remove) or just picks one.
  std::string pick(std::vector<std::string>& own, bool take) {
    std::uniform_int_distribution<std::size_t> d(0, own.size() - 1);
    const std::size_t i = d(rng_);
    std::string id = own[i];
    if (take) own.erase(own.begin() + std::ptrdiff_t(i));
    return id;
  }

  json::array random_position(double y_lo, double y_hi) {
    std::uniform_real_distribution<double> ux(box_.x0, box_.x1), uz(box_.z0, box_.z1), uy(y_lo, y_hi);
    return json::array{std::round(ux(rng_) * 100) / 100, std::round(uy(rng_) * 100) / 100,
                       std::round(uz(rng_) * 100) / 100};
  }

  std::string random_colour() {
    std::uniform_int_distribution<int> c(40, 255);
    char buf[8];
    std::snprintf(buf, sizeof buf, "#%02x%02x%02x", c(rng_), c(rng_), c(rng_));
    return buf;
  }

  // A random valid edit. Updates and removes name only this editor's own objects,
  // so that they never meet another editor's remove; the sun and the ambient light
  // are everyone's, so an undo of them may be refused (conflict). While an undo or
  // redo is on its way, what it will add or remove is unknown: then only edits
  // that name no id go out.
  json::object choose_edit() {
    constexpr std::size_t cap_models = 6, cap_lights = 3, cap_sprites = 3;
    std::uniform_real_distribution<double> u(0, 1);
    const bool ids_ok = undos_in_flight_ == 0;
    const bool can_model = !assets_.models.empty(), can_sprite = !assets_.textures.empty();
    // Weights of: model add, update, remove; light add, update, remove; sprite add,
    // update, remove; sun; ambient; undo; redo.
    std::array<double, 13> w{8, 25, 5, 4, 10, 3, 4, 8, 3, 6, 6, 12, 6};
    if (!can_model) w[0] = w[1] = w[2] = 0;
    if (!can_sprite) w[6] = w[7] = w[8] = 0;
    if (!ids_ok) w[1] = w[2] = w[4] = w[5] = w[7] = w[8] = w[11] = w[12] = 0;
    if (models_.size() >= cap_models) w[0] = 0;
    if (lights_.size() >= cap_lights) w[3] = 0;
    if (sprites_.size() >= cap_sprites) w[6] = 0;
    if (models_.empty()) w[0] += w[1] + w[2], w[1] = w[2] = 0;
    if (lights_.empty()) w[3] += w[4] + w[5], w[4] = w[5] = 0;
    if (sprites_.empty()) w[6] += w[7] + w[8], w[7] = w[8] = 0;
    if (w[0] == 0 && models_.size() >= cap_models && ids_ok) w[2] += 4;  // full: make room
    if (w[3] == 0 && lights_.size() >= cap_lights && ids_ok) w[5] += 2;
    if (w[6] == 0 && sprites_.size() >= cap_sprites && ids_ok) w[8] += 2;
    std::discrete_distribution<int> which(w.begin(), w.end());
    switch (which(rng_)) {
      case 0: {
        std::uniform_int_distribution<std::size_t> a(0, assets_.models.size() - 1);
        std::uniform_int_distribution<int> yaw(0, 359);
        return {{"op", "add_model"},
                {"asset", assets_.models[a(rng_)]},
                {"position", random_position(0, 0)},
                {"rotation", json::array{0, yaw(rng_), 0}},
                {"scale", std::round((0.6 + 0.8 * u(rng_)) * 100) / 100},
                {"color", random_colour()}};
      }
      case 1: {
        json::object op{{"op", "update_model"}, {"id", pick(models_, false)}};
        const double r = u(rng_);
        if (r < 0.5) {
          op["position"] = random_position(0, 0);
        } else if (r < 0.75) {
          std::uniform_int_distribution<int> yaw(0, 359);
          op["rotation"] = json::array{0, yaw(rng_), 0};
        } else if (r < 0.9) {
          op["color"] = random_colour();
        } else {
          op["scale"] = std::round((0.6 + 0.8 * u(rng_)) * 100) / 100;
        }
        return op;
      }
      case 2:
        return {{"op", "remove_model"}, {"id", pick(models_, true)}};
      case 3:
        return {{"op", "add_light"},
                {"position", random_position(1.2, 2.6)},
                {"power", std::round((1 + 5 * u(rng_)) * 10) / 10},
                {"color", random_colour()}};
      case 4: {
        json::object op{{"op", "update_light"}, {"id", pick(lights_, false)}};
        const double r = u(rng_);
        if (r < 0.5)
          op["position"] = random_position(1.2, 2.6);
        else if (r < 0.8)
          op["power"] = std::round((1 + 5 * u(rng_)) * 10) / 10;
        else
          op["color"] = random_colour();
        return op;
      }
      case 5:
        return {{"op", "remove_light"}, {"id", pick(lights_, true)}};
      case 6: {
        std::uniform_int_distribution<std::size_t> t(0, assets_.textures.size() - 1);
        return {{"op", "add_sprite"},
                {"texture", assets_.textures[t(rng_)]},
                {"position", random_position(0, 0)},
                {"size", json::array{0.8, 1.2}},
                {"target", random_position(0, 0)},
                {"speed", std::round((0.3 + 1.2 * u(rng_)) * 10) / 10},
                {"loop", true}};
      }
      case 7: {
        json::object op{{"op", "update_sprite"}, {"id", pick(sprites_, false)}};
        if (u(rng_) < 0.5) {
          op["position"] = random_position(0, 0);
        } else {
          op["target"] = random_position(0, 0);
          op["speed"] = std::round((0.3 + 1.2 * u(rng_)) * 10) / 10;
        }
        return op;
      }
      case 8:
        return {{"op", "remove_sprite"}, {"id", pick(sprites_, true)}};
      case 9: {
        std::uniform_real_distribution<double> d(-0.6, 0.6);
        return {
            {"op", "set_sun"},
            {"direction", json::array{std::round(d(rng_) * 100) / 100, -1, std::round(d(rng_) * 100) / 100}},
            {"power", std::round((0.2 + 0.4 * u(rng_)) * 100) / 100}};
      }
      case 10:
        return {{"op", "set_ambient"}, {"ambient", std::round((0.1 + 0.2 * u(rng_)) * 100) / 100}};
      case 11:
        return {{"op", "undo"}};
      default:
        return {{"op", "redo"}};
    }
  }

  tcp::resolver resolver_;
  websocket::stream<beast::tcp_stream> ws_;
  net::steady_timer timer_;
  const soak_config& cfg_;
  soak_phase& phase_;
  client_role role_;
  int index_;
  bool editor_token_;
  std::mt19937 rng_;
  beast::flat_buffer buffer_;
  std::deque<std::string> queue_;
  std::string host_header_;
  std::string failure_;
  std::string client_id_;
  json::object scene_;
  client_stats stats_;
  frame_checker checker_;
  bool open_ = false;
  bool joined_ = false;
  bool writing_ = false;
  bool closing_ = false;
  bool close_started_ = false;
  bool finished_ = false;
  bool halted_ = false;
  std::uint32_t seq_ = 0;
  std::uint64_t frames_seen_ = 0;
  std::uint64_t timer_generation_ = 0;
  level_box box_;
  level_assets assets_;

  // Walking.
  gait gait_ = gait::walk;
  bool turn_left_ = false;
  double look_rate_ = 0;
  std::set<std::string> held_;
  clock_type::time_point last_keys_{};
  clock_type::time_point next_change_{};
  bool have_position_ = false;
  double x_ = 0, z_ = 0, yaw_ = 0;

  // Editing.
  clock_type::time_point next_edit_{};
  std::map<std::uint32_t, std::string> outstanding_;  // seq -> op, until answered
  int undos_in_flight_ = 0;
  std::vector<std::string> models_, lights_, sprites_;
};

// ---------------------------------------------------------------------------------
// The soak.

struct memory_sample {
  double t;       // seconds since the soak began
  long long rss;  // KiB
};

struct soak_result {
  double seconds = 0;
  bool all_joined = false;
  std::string join_failure;
  std::vector<memory_sample> rss;
  long long rss_at_start = -1, rss_max = -1, rss_last = -1;  // sampled, KiB
  long long hwm_end = -1, rss_end = -1;                      // /proc at the end, KiB
  double server_cpu = -1, bench_cpu = 0, other_cpu = -1;
  std::array<double, 3> load_start{}, load_end{};
  double drain_seconds = 0;
  bool drained = false;
};

std::array<double, 3> load_average() {
  std::array<double, 3> l{-1, -1, -1};
  std::ifstream in("/proc/loadavg");
  in >> l[0] >> l[1] >> l[2];
  return l;
}

soak_result run_soak(std::vector<std::unique_ptr<soak_client>>& clients, net::io_context& ioc,
                     soak_phase& phase, double seconds, pid_t server_pid,
                     const std::function<bool()>& server_alive) {
  soak_result result;
  for (auto& c : clients) c->start();
  net::steady_timer timer(ioc), sampler(ioc);
  const auto join_deadline = clock_type::now() + 20s;
  double server_cpu0 = -1, bench_cpu0 = 0, busy0 = -1;
  clock_type::time_point close_deadline{}, drain_start{}, drain_deadline{};

  std::function<void()> wait_closed = [&] {
    if (std::all_of(clients.begin(), clients.end(), [](auto& c) { return c->finished(); })) return;
    if (clock_type::now() > close_deadline) {
      for (auto& c : clients) c->force_close();
      return;
    }
    timer.expires_after(20ms);
    timer.async_wait([&](beast::error_code ec) {
      if (!ec) wait_closed();
    });
  };
  auto close_all = [&] {
    sampler.cancel();
    for (auto& c : clients) c->close();
    close_deadline = clock_type::now() + 3s;
    wait_closed();
  };

  auto sample = [&] {
    const long long kib = process_status_kib(server_pid, "VmRSS");
    if (kib < 0) return;
    result.rss.push_back({seconds_between(phase.start, clock_type::now()), kib});
    result.rss_max = std::max(result.rss_max, kib);
    result.rss_last = kib;
    if (result.rss_at_start < 0) result.rss_at_start = kib;
  };
  std::function<void()> sample_each_second = [&] {
    sample();
    sampler.expires_after(1s);
    sampler.async_wait([&](beast::error_code ec) {
      if (!ec) sample_each_second();
    });
  };

  // After the soak, until every edit is answered and every client has every op.
  std::function<void()> drain = [&] {
    std::uint64_t last = 0;
    for (auto& c : clients) last = std::max(last, c->stats().last_op_seq);
    const bool done = std::all_of(clients.begin(), clients.end(), [&](auto& c) {
      return !c->finished() && c->settled() && c->stats().last_op_seq == last;
    });
    const bool hopeless = std::all_of(clients.begin(), clients.end(), [](auto& c) { return c->finished(); });
    if (done || hopeless || clock_type::now() > drain_deadline || !server_alive()) {
      result.drained = done;
      result.drain_seconds = seconds_between(drain_start, clock_type::now());
      // The memory now, before the clients go.
      result.hwm_end = process_status_kib(server_pid, "VmHWM");
      result.rss_end = process_status_kib(server_pid, "VmRSS");
      for (auto& c : clients) c->count_unanswered();
      return close_all();
    }
    timer.expires_after(20ms);
    timer.async_wait([&](beast::error_code ec) {
      if (!ec) drain();
    });
  };

  auto finish = [&] {
    phase.measuring = false;
    phase.end = clock_type::now();
    result.seconds = seconds_between(phase.start, phase.end);
    sample();
    sampler.cancel();
    const double now_cpu = process_cpu_seconds(server_pid);
    if (server_cpu0 >= 0 && now_cpu >= 0) result.server_cpu = (now_cpu - server_cpu0) / result.seconds;
    result.bench_cpu = (process_cpu_seconds(::getpid()) - bench_cpu0) / result.seconds;
    if (busy0 >= 0 && result.server_cpu >= 0)
      result.other_cpu = std::max(
          0.0, (machine_busy_seconds() - busy0) / result.seconds - result.bench_cpu - result.server_cpu);
    result.load_end = load_average();
    for (auto& c : clients) c->halt();
    drain_start = clock_type::now();
    drain_deadline = drain_start + 10s;
    drain();
  };

  auto begin = [&] {
    result.all_joined = true;
    phase.measuring = true;
    phase.start = clock_type::now();
    result.load_start = load_average();
    server_cpu0 = process_cpu_seconds(server_pid);
    bench_cpu0 = process_cpu_seconds(::getpid());
    busy0 = machine_busy_seconds();
    sample_each_second();
    for (auto& c : clients) c->go();
    timer.expires_after(
        std::chrono::duration_cast<clock_type::duration>(std::chrono::duration<double>(seconds)));
    timer.async_wait([&](beast::error_code ec) {
      if (!ec) finish();
    });
  };

  std::function<void()> wait_joined = [&] {
    const bool all_ready = std::all_of(clients.begin(), clients.end(), [](auto& c) { return c->ready(); });
    const bool any_failed =
        std::any_of(clients.begin(), clients.end(), [](auto& c) { return !c->failure_text().empty(); });
    if (all_ready) {
      // The level as the first client got it: where to walk and what to add.
      const level_box box = box_of(clients.front()->scene());
      const level_assets assets = assets_of(clients.front()->scene());
      for (auto& c : clients) c->set_level(box, assets);
      return begin();
    }
    if (any_failed || clock_type::now() > join_deadline) {
      result.join_failure = any_failed ? "a client failed while joining"
                                       : "not every client joined and got a frame within 20 s";
      return close_all();
    }
    timer.expires_after(20ms);
    timer.async_wait([&](beast::error_code ec) {
      if (!ec) wait_joined();
    });
  };
  wait_joined();
  ioc.run();
  return result;
}

// ---------------------------------------------------------------------------------
// The report.

std::string mib(long long kib) {
  return kib < 0 ? std::string("-") : fmt("%.1f", double(kib) / 1024.0);
}

std::string codes(const std::map<std::string, std::uint64_t>& m) {
  std::string out;
  for (const auto& [code, n] : m)
    out += (out.empty() ? "" : " ") + (code.empty() ? "?" : code) + "=" + std::to_string(n);
  return out.empty() ? "-" : out;
}

json::object codes_json(const std::map<std::string, std::uint64_t>& m) {
  json::object o;
  for (const auto& [code, n] : m) o[code.empty() ? "?" : code] = n;
  return o;
}

double round_to(double v, double step) {
  return std::round(v / step) * step;
}

// JSON text as json::serialize writes it, but with numbers as people write them
// (3.3, 60, not 3.3000000000000003E0, 6E1).
void write_json(std::string& out, const json::value& v) {
  switch (v.kind()) {
    case json::kind::object: {
      out += '{';
      bool first = true;
      for (const auto& [key, value] : v.get_object()) {
        if (!first) out += ',';
        first = false;
        out += json::serialize(json::string(key));
        out += ':';
        write_json(out, value);
      }
      out += '}';
      break;
    }
    case json::kind::array: {
      out += '[';
      bool first = true;
      for (const auto& value : v.get_array()) {
        if (!first) out += ',';
        first = false;
        write_json(out, value);
      }
      out += ']';
      break;
    }
    case json::kind::double_: {
      const double d = v.get_double();
      out += std::isfinite(d) ? fmt("%.10g", d) : std::string("null");
      break;
    }
    default:
      out += json::serialize(v);
  }
}

// The fewest frames a client got in one whole second of the soak (the last,
// partial second left out).
std::uint32_t slowest_second(const client_stats& s, double seconds) {
  const auto whole = std::size_t(std::floor(seconds));
  if (whole == 0) return 0;
  std::uint32_t least = UINT32_MAX;
  for (std::size_t i = 0; i < whole; ++i)
    least = std::min(least, i < s.frames_by_second.size() ? s.frames_by_second[i] : 0u);
  return least;
}

// VmRSS at the sample nearest the middle of the soak; -1 without samples.
long long rss_halfway(const std::vector<memory_sample>& rss) {
  return rss.empty() ? -1 : rss[rss.size() / 2].rss;
}

// How fast VmRSS grew from the middle of the soak to its end, KiB a second: after
// the first half the server has warmed up, so growth here is what a longer run
// would keep adding.
double rss_growth_second_half(const std::vector<memory_sample>& rss) {
  if (rss.size() < 3) return 0;
  const auto& a = rss[rss.size() / 2];
  const auto& b = rss.back();
  return b.t > a.t ? double(b.rss - a.rss) / (b.t - a.t) : 0;
}

struct fps_summary {
  double mean = 0, min = 0, max = 0;
  std::uint32_t worst_second = 0;
};

fps_summary summarize_fps(const std::vector<const soak_client*>& group, double seconds) {
  fps_summary f;
  if (group.empty() || seconds <= 0) return f;
  double sum = 0;
  f.min = 1e9;
  f.worst_second = UINT32_MAX;
  for (const auto* c : group) {
    const double fps = double(c->stats().frames) / seconds;
    sum += fps;
    f.min = std::min(f.min, fps);
    f.max = std::max(f.max, fps);
    f.worst_second = std::min(f.worst_second, slowest_second(c->stats(), seconds));
  }
  f.mean = sum / double(group.size());
  return f;
}

int report(const options& o, const soak_config& cfg, const soak_result& r,
           const std::vector<std::unique_ptr<soak_client>>& clients, server_process& server,
           const std::string& binary) {
  std::vector<std::string> failed;  // the invariants that do not hold
  std::vector<const soak_client*> walkers, editors;
  for (const auto& c : clients) (c->role() == client_role::walker ? walkers : editors).push_back(c.get());
  if (!r.all_joined) failed.push_back(r.join_failure.empty() ? "not every client joined" : r.join_failure);

  // The op stream: the same start and end, no gaps, the same count everywhere.
  std::optional<std::uint64_t> base;
  bool same_base = true;
  std::uint64_t final_seq = 0;
  for (const auto& c : clients) {
    const auto& s = c->stats();
    if (s.welcome_op_seq) {
      if (!base) base = s.welcome_op_seq;
      if (*s.welcome_op_seq != *base) same_base = false;
    }
    final_seq = std::max(final_seq, s.last_op_seq);
  }
  const std::uint64_t total_ops = base ? final_seq - *base : 0;
  std::uint64_t gaps = 0, mismatched = 0;
  for (const auto& c : clients) {
    const auto& s = c->stats();
    gaps += s.gaps;
    if (s.ops_seen != total_ops || s.last_op_seq != final_seq) ++mismatched;
  }
  if (!same_base) failed.push_back("the clients' welcomes gave different op_seq");
  if (gaps) failed.push_back(std::to_string(gaps) + " gaps in the clients' op_seq streams");
  if (mismatched)
    failed.push_back(std::to_string(mismatched) + " clients saw another number of ops than " +
                     std::to_string(total_ops));

  // The editors: every edit answered, confirmed ones are the ops everyone saw.
  std::uint64_t sent = 0, confirmed = 0, unanswered = 0, stray = 0;
  std::map<std::string, std::uint64_t> refusals, sent_by_op;
  for (const auto* c : editors) {
    const auto& s = c->stats();
    sent += s.edits_sent;
    confirmed += s.confirmed;
    unanswered += s.unanswered;
    stray += s.stray_answers;
    for (const auto& [k, n] : s.refusals) refusals[k] += n;
    for (const auto& [k, n] : s.sent_by_op) sent_by_op[k] += n;
  }
  std::uint64_t refused = 0;
  for (const auto& [k, n] : refusals) refused += n;
  if (unanswered) failed.push_back(std::to_string(unanswered) + " edits got neither applied nor error");
  if (stray) failed.push_back(std::to_string(stray) + " applied ops answered no outstanding edit");
  if (confirmed != total_ops)
    failed.push_back("the editors had " + std::to_string(confirmed) + " edits confirmed, the clients saw " +
                     std::to_string(total_ops) + " ops");
  // Every client attributes the ops to the same editors, each editor its own count.
  for (const auto& c : clients)
    for (const auto* e : editors) {
      const auto& by = c->stats().ops_by_editor;
      const auto it = by.find(e->client_id());
      const std::uint64_t n = it == by.end() ? 0 : it->second;
      if (n != e->stats().confirmed) {
        failed.push_back(c->name() + " saw " + std::to_string(n) + " ops by " + e->name() + ", which had " +
                         std::to_string(e->stats().confirmed) + " confirmed");
        break;
      }
    }

  // Errors and closes.
  std::uint64_t unexpected = 0, closes = 0, notes = 0;
  std::map<std::string, std::uint64_t> errors;
  for (const auto& c : clients) {
    const auto& s = c->stats();
    unexpected += s.unexpected_errors;
    for (const auto& [k, n] : s.errors) errors[k] += n;
    notes += s.protocol_problems;
    if (!c->failure_text().empty()) ++closes;
  }
  if (unexpected) failed.push_back(std::to_string(unexpected) + " unexpected error messages");
  if (closes)
    failed.push_back(std::to_string(closes) + " clients lost their connection or could not connect");
  if (notes) failed.push_back(std::to_string(notes) + " frames or messages that break the protocol");

  const fps_summary wf = summarize_fps(walkers, r.seconds), ef = summarize_fps(editors, r.seconds);
  for (const auto& c : clients)
    if (r.all_joined && c->stats().frames == 0) failed.push_back(c->name() + " got no frame during the soak");

  // The server: alive to the end, and it stops cleanly.
  const bool alive = server.running();
  if (!alive) failed.push_back("the server died during the soak (" + server.ended().value_or("?") + ")");
  server.stop();
  if (alive && !server.ended_cleanly())
    failed.push_back("the server did not stop cleanly on SIGTERM (" + server.ended().value_or("?") + ")");

  // What the server logged at warning level and above.
  std::uint64_t log_warnings = 0, log_errors = 0;
  std::vector<std::string> log_lines;
  {
    std::ifstream in(server.log_path());
    for (std::string line; std::getline(in, line);) {
      const bool err =
          line.find("] [error] ") != std::string::npos || line.find("] [critical] ") != std::string::npos;
      const bool warn = line.find("] [warning] ") != std::string::npos;
      if (err) ++log_errors;
      if (warn) ++log_warnings;
      if ((err || warn) && log_lines.size() < 5) log_lines.push_back(line.substr(0, 200));
    }
  }
  if (log_errors) failed.push_back(std::to_string(log_errors) + " error lines in the server's log");

  // The table.
  std::printf("\n%-9s  %-6s  %7s  %6s  %8s  %8s  %5s  %6s  %6s  %9s  %-28s  %s\n", "client", "token",
              "frames", "fps", "worst 1s", "ops seen", "gaps", "inputs", "edits", "confirmed", "refused",
              "errors");
  for (const auto& c : clients) {
    const auto& s = c->stats();
    const bool ed = c->role() == client_role::editor;
    std::printf("%-9s  %-6s  %7llu  %6.1f  %8u  %8llu  %5llu  %6s  %6s  %9s  %-28s  %s\n", c->name().c_str(),
                c->editor_token() ? "editor" : "viewer", static_cast<unsigned long long>(s.frames),
                r.seconds > 0 ? double(s.frames) / r.seconds : 0.0, slowest_second(s, r.seconds),
                static_cast<unsigned long long>(s.ops_seen), static_cast<unsigned long long>(s.gaps),
                ed ? "-" : std::to_string(s.inputs_sent).c_str(),
                ed ? std::to_string(s.edits_sent).c_str() : "-",
                ed ? std::to_string(s.confirmed).c_str() : "-", ed ? codes(s.refusals).c_str() : "-",
                codes(s.errors).c_str());
  }

  const double secs = std::max(r.seconds, 1e-9);
  std::printf("\nsoak: %.1f s, %zu walkers + %zu editors, view %dx%d %s q%d max_fps %d\n", r.seconds,
              walkers.size(), editors.size(), cfg.width, cfg.height, cfg.format.c_str(), cfg.quality,
              cfg.max_fps);
  const double growth = rss_growth_second_half(r.rss);
  std::printf(
      "server memory: VmHWM %s MiB at the end; VmRSS %s MiB at the end; VmRSS sampled each second (%zu "
      "samples): %s at the start, %s halfway, max %s, last %s MiB; growth over the second half %s KiB/s\n",
      mib(r.hwm_end).c_str(), mib(r.rss_end).c_str(), r.rss.size(), mib(r.rss_at_start).c_str(),
      mib(rss_halfway(r.rss)).c_str(), mib(r.rss_max).c_str(), mib(r.rss_last).c_str(),
      fmt("%.1f", growth).c_str());
  std::printf("ops: %llu applied (%.1f/s); op_seq %llu..%llu; every client saw all of them in order: %s\n",
              static_cast<unsigned long long>(total_ops), double(total_ops) / secs,
              static_cast<unsigned long long>(base.value_or(0) + (total_ops ? 1 : 0)),
              static_cast<unsigned long long>(final_seq),
              gaps == 0 && mismatched == 0 && same_base ? "yes" : "NO");
  std::printf(
      "edits: %llu sent (%.1f/s), %llu confirmed, %llu refused (%s), %llu unanswered; sent by op: %s\n",
      static_cast<unsigned long long>(sent), double(sent) / secs, static_cast<unsigned long long>(confirmed),
      static_cast<unsigned long long>(refused), codes(refusals).c_str(),
      static_cast<unsigned long long>(unanswered), codes(sent_by_op).c_str());
  std::printf(
      "errors: %llu unexpected; every error by code: %s; lost connections %llu; protocol notes %llu; "
      "server log: %llu warnings, %llu errors\n",
      static_cast<unsigned long long>(unexpected), codes(errors).c_str(),
      static_cast<unsigned long long>(closes), static_cast<unsigned long long>(notes),
      static_cast<unsigned long long>(log_warnings), static_cast<unsigned long long>(log_errors));
  std::printf(
      "fps: walkers mean %.1f, min %.1f, max %.1f (fewest frames in one second %u); editors mean %.1f, min "
      "%.1f\n",
      wf.mean, wf.min, wf.max, wf.worst_second == UINT32_MAX ? 0 : wf.worst_second, ef.mean, ef.min);
  std::printf(
      "cpu: server %s, bench %.0f%%, other %s (100%% = one core, %u cores); load average %.2f %.2f %.2f at "
      "the "
      "start, %.2f %.2f %.2f at the end\n",
      r.server_cpu < 0 ? "-" : fmt("%.0f%%", 100 * r.server_cpu).c_str(), 100 * r.bench_cpu,
      r.other_cpu < 0 ? "-" : fmt("%.0f%%", 100 * r.other_cpu).c_str(), std::thread::hardware_concurrency(),
      r.load_start[0], r.load_start[1], r.load_start[2], r.load_end[0], r.load_end[1], r.load_end[2]);
  std::printf("after the soak: %s in %.2f s; server %s\n",
              r.drained ? "every edit answered and every client up to date" : "NOT drained", r.drain_seconds,
              server.ended().value_or("?").c_str());

  bool any_notes = false;
  for (const auto& c : clients) {
    if (c->stats().notes.empty() && c->failure_text().empty()) continue;
    if (!any_notes) std::printf("\nnotes:\n");
    any_notes = true;
    if (!c->failure_text().empty())
      std::printf("  %s: FAILED %s\n", c->name().c_str(), c->failure_text().c_str());
    for (const auto& n : c->stats().notes) std::printf("  %s: %s\n", c->name().c_str(), n.c_str());
  }
  if (!log_lines.empty()) {
    std::printf("\nserver log (%s), first warnings and errors:\n", server.log_path().c_str());
    for (const auto& l : log_lines) std::printf("  | %s\n", l.c_str());
  }

  std::printf("\ninvariants: %s\n", failed.empty() ? "all hold" : "FAILED");
  for (const auto& f : failed) std::printf("  FAILED %s\n", f.c_str());

  // The JSON line.
  json::object j;
  j["tool"] = "roomcast-soak";
  j["ok"] = failed.empty();
  j["seconds"] = round_to(r.seconds, 0.01);
  j["walkers"] = walkers.size();
  j["editors"] = editors.size();
  j["size"] = std::to_string(cfg.width) + "x" + std::to_string(cfg.height);
  j["format"] = cfg.format;
  j["quality"] = cfg.quality;
  j["max_fps"] = cfg.max_fps;
  j["edit_rate"] = cfg.edit_rate;
  j["level"] = o.level;
  j["server"] = binary;
  j["cores"] = std::thread::hardware_concurrency();
  j["load_start"] = json::array{r.load_start[0], r.load_start[1], r.load_start[2]};
  j["load_end"] = json::array{r.load_end[0], r.load_end[1], r.load_end[2]};
  json::object mem{{"vm_hwm_kib", r.hwm_end},
                   {"vm_rss_end_kib", r.rss_end},
                   {"rss_start_kib", r.rss_at_start},
                   {"rss_max_kib", r.rss_max},
                   {"rss_last_kib", r.rss_last},
                   {"rss_halfway_kib", rss_halfway(r.rss)},
                   {"rss_growth_second_half_kib_per_s", round_to(growth, 0.1)}};
  json::array series;
  for (const auto& s : r.rss) series.emplace_back(s.rss);
  mem["rss_kib_each_second"] = std::move(series);
  j["memory"] = std::move(mem);
  j["ops"] = {{"applied", total_ops},
              {"per_s", round_to(double(total_ops) / secs, 0.01)},
              {"first_op_seq", base.value_or(0) + (total_ops ? 1 : 0)},
              {"last_op_seq", final_seq},
              {"gaps", gaps},
              {"clients_mismatched", mismatched}};
  j["edits"] = {{"sent", sent},
                {"per_s", round_to(double(sent) / secs, 0.01)},
                {"confirmed", confirmed},
                {"refused", codes_json(refusals)},
                {"unanswered", unanswered},
                {"sent_by_op", codes_json(sent_by_op)}};
  j["errors"] = {
      {"unexpected", unexpected}, {"by_code", codes_json(errors)},       {"lost_connections", closes},
      {"protocol_notes", notes},  {"server_log_warnings", log_warnings}, {"server_log_errors", log_errors}};
  j["fps"] = {{"walkers_mean", round_to(wf.mean, 0.01)},
              {"walkers_min", round_to(wf.min, 0.01)},
              {"walkers_max", round_to(wf.max, 0.01)},
              {"walkers_fewest_in_a_second", wf.worst_second == UINT32_MAX ? 0 : wf.worst_second},
              {"editors_mean", round_to(ef.mean, 0.01)},
              {"editors_min", round_to(ef.min, 0.01)}};
  json::array per_client;
  std::uint64_t frames = 0, bytes = 0, render_us = 0, encode_us = 0;
  for (const auto& c : clients) {
    const auto& s = c->stats();
    frames += s.frames;
    bytes += s.bytes;
    render_us += s.render_us;
    encode_us += s.encode_us;
    json::object pc{{"name", c->name()},
                    {"token", c->editor_token() ? "editor" : "viewer"},
                    {"frames", s.frames},
                    {"fps", round_to(double(s.frames) / secs, 0.01)},
                    {"fewest_in_a_second", slowest_second(s, r.seconds)},
                    {"ops_seen", s.ops_seen},
                    {"gaps", s.gaps},
                    {"errors", codes_json(s.errors)}};
    if (c->role() == client_role::editor) {
      pc["edits_sent"] = s.edits_sent;
      pc["confirmed"] = s.confirmed;
      pc["refused"] = codes_json(s.refusals);
    } else {
      pc["inputs_sent"] = s.inputs_sent;
      pc["steered_back"] = s.steered_back;
    }
    per_client.emplace_back(std::move(pc));
  }
  if (frames) {
    j["render_ms"] = round_to(double(render_us) / double(frames) / 1000.0, 0.001);
    j["encode_ms"] = round_to(double(encode_us) / double(frames) / 1000.0, 0.001);
    j["kib_per_frame"] = round_to(double(bytes) / double(frames) / 1024.0, 0.1);
  }
  j["cpu"] = {{"server", round_to(r.server_cpu, 0.01)},
              {"bench", round_to(r.bench_cpu, 0.01)},
              {"other", round_to(r.other_cpu, 0.01)}};
  j["server_exit"] = server.ended().value_or("");
  j["clients"] = std::move(per_client);
  json::array failures;
  for (const auto& f : failed) failures.emplace_back(f);
  j["failures"] = std::move(failures);
  std::string line;
  write_json(line, j);
  std::printf("\n%s\n", line.c_str());
  std::fflush(stdout);
  if (!o.json_file.empty()) {
    std::ofstream out(o.json_file, std::ios::app);
    out << line << "\n";
  }
  return failed.empty() ? 0 : 1;
}

int run(int argc, char** argv) {
  options o;
  CLI::App app{
      "roomcast-soak: walkers and editors in one session; memory, errors, op streams, frames per second"};
  app.add_option("--seconds", o.seconds, "how long the soak runs (default 60)")
      ->check(CLI::Range(1.0, 86400.0));
  app.add_option("--walkers", o.walkers, "walking clients (default 16)")->check(CLI::Range(0, 256));
  app.add_option("--editors", o.editors, "editing clients (default 4)")->check(CLI::Range(0, 256));
  app.add_option("--walker-role", o.walker_role,
                 "token the walkers join with: viewer, editor, or mixed (every other one; default)")
      ->check(CLI::IsMember({"viewer", "editor", "mixed"}));
  app.add_option("--edit-rate", o.edit_rate, "edits a second each editor sends on average (default 20)")
      ->check(CLI::Range(0.1, 100.0));
  app.add_option("--size", o.size, "view size WxH (default 640x360)");
  app.add_option("--format", o.format, "frame format: jpeg or png (default jpeg)")
      ->check(CLI::IsMember({"jpeg", "png"}));
  app.add_option("--quality", o.quality, "JPEG quality (default 75)")->check(CLI::Range(1, 100));
  app.add_option("--max-fps", o.max_fps, "max_fps asked in the view message (default 60)")
      ->check(CLI::Range(1, 120));
  app.add_option("--seed", o.seed, "seed of the walkers' and editors' choices (default 1)");
  app.add_option("--server", o.server,
                 "roomcast binary to start (default: found beside this build, build/release, build/server)");
  app.add_option("--levels", o.levels, "levels folder for the server")->capture_default_str();
  app.add_option("--level", o.level, "level to open (default \"default\")");
  app.add_option("--web", o.web, "web folder for the server")->capture_default_str();
  app.add_option("--server-threads", o.server_threads, "--threads for the server");
  app.add_option("--server-log", o.server_log,
                 "where the server's output goes (default /tmp/roomcast-soak-PID.log)");
  app.add_option("--json", o.json_file, "also append the JSON line to this file");
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    return app.exit(e);
  }

  try {
    if (o.walkers + o.editors == 0) throw failure{"no clients: --walkers and --editors are both 0"};
    soak_config cfg;
    std::tie(cfg.width, cfg.height) = parse_size(o.size);
    cfg.format = o.format;
    cfg.quality = o.quality;
    cfg.max_fps = o.max_fps;
    cfg.edit_rate = o.edit_rate;
    cfg.seed = o.seed;

    const std::string binary = o.server.empty() ? find_server_binary() : o.server;
    // Port 0: the server picks a free one and prints it.
    std::vector<std::string> args{"--host", "127.0.0.1", "--port", "0",     "--levels",
                                  o.levels, "--level",   o.level,  "--web", o.web};
    if (o.server_threads) args.insert(args.end(), {"--threads", std::to_string(*o.server_threads)});
    const std::string log =
        o.server_log.empty() ? "/tmp/roomcast-soak-" + std::to_string(::getpid()) + ".log" : o.server_log;
    server_process server(binary, args, log);
    cfg.where = server.wait_ready(30s);
    if (cfg.where.port.empty() || cfg.where.port == "0")
      throw failure{"the server printed no port; its output:\n" + server.tail_of_log()};
    const bool mixed = o.walker_role == "mixed";
    if (o.walker_role != "editor" && o.walkers > 0 && cfg.where.viewer_token.empty())
      throw failure{"the server printed no \"viewer link:\"; use --walker-role editor"};

    std::printf("roomcast-soak: started %s (pid %d, log %s)\n", binary.c_str(), int(server.pid()),
                log.c_str());
    std::printf(
        "ws://%s:%s%s session %s; %d walkers (%s) + %d editors at ~%g edits/s each; view %dx%d %s q%d "
        "max_fps %d; %g s; %u cores\n",
        cfg.where.host.c_str(), cfg.where.port.c_str(), cfg.where.path.c_str(), cfg.where.session.c_str(),
        o.walkers, mixed ? "every other one with the editor token" : (o.walker_role + " token").c_str(),
        o.editors, o.edit_rate, cfg.width, cfg.height, cfg.format.c_str(), cfg.quality, cfg.max_fps,
        o.seconds, std::thread::hardware_concurrency());
    std::fflush(stdout);

    net::io_context ioc;
    soak_phase phase;
    std::vector<std::unique_ptr<soak_client>> clients;
    for (int i = 0; i < o.walkers; ++i) {
      const bool editor_token = o.walker_role == "editor" || (mixed && i % 2 == 1);
      clients.push_back(std::make_unique<soak_client>(ioc, cfg, phase, client_role::walker, i, editor_token));
    }
    for (int i = 0; i < o.editors; ++i)
      clients.push_back(std::make_unique<soak_client>(ioc, cfg, phase, client_role::editor, i, true));
    const pid_t pid = server.pid();
    const soak_result r = run_soak(clients, ioc, phase, o.seconds, pid, [&] { return server.running(); });
    return report(o, cfg, r, clients, server, binary);
  } catch (const failure& f) {
    std::fprintf(stderr, "roomcast-soak: %s\n", f.message.c_str());
    return 2;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "roomcast-soak: %s\n", e.what());
    return 2;
  }
}

}  // namespace
}  // namespace roomcast::bench

int main(int argc, char** argv) {
  return roomcast::bench::run(argc, argv);
}
