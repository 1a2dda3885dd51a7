// roomcast-latency: input-to-frame latency and frame rate of a roomcast server as N
// WebSocket clients on this machine see them. A benchmark, not a test: it reports
// numbers, checks the frames it gets against protocol v1, and fails only when it
// cannot measure at all.
//
// Each client joins the session as an editor, asks for a view, then repeatedly sends
// one input message with a new "seq" and waits for the first frame whose header
// says that input was applied (bytes 8..11 >= seq). The time between the two is one
// latency sample. Every frame is acked at once, as a browser that draws instantly
// would. All clients run on one thread so the benchmark takes as little CPU from the
// server as it can: it never decodes a JPEG.
//
// --scenario edit measures a shared session instead: one editor moves a model
// continuously (an update_model edit every --edit-gap ms) while N viewers, joined
// with the viewer token, look at it. Each viewer times, per edit, the editor's send
// to the first frame that rendered after the viewer got the edit's "applied"; every
// client's frames per second are counted as well.

#include <unistd.h>

#include <algorithm>
#include <array>
#include <chrono>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <deque>
#include <filesystem>
#include <fstream>
#include <functional>
#include <iostream>
#include <memory>
#include <optional>
#include <random>
#include <sstream>
#include <string>
#include <thread>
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
namespace fs = std::filesystem;
using tcp = net::ip::tcp;
using clock_type = std::chrono::steady_clock;
using namespace std::chrono_literals;

// ---------------------------------------------------------------------------------
// Options and the runs they ask for.

enum class input_kind { key, keys, look };
enum class scenario_kind { input, edit };

struct options {
  std::string clients = "1,2,4,8";
  std::string sizes = "1280x720";
  bool plan_given = false;
  double seconds = 10;
  double warmup = 1;
  std::string input = "key";
  int gap_ms = 50;
  int timeout_ms = 2000;
  std::string format = "jpeg";
  int quality = 75;
  int max_fps = 60;
  std::string server;
  std::string levels = ROOMCAST_SOURCE_DIR "/levels";
  std::string level = "default";
  std::string web = ROOMCAST_SOURCE_DIR "/web";
  std::optional<int> server_threads;
  std::string server_log;
  std::string url;
  std::string token;
  std::string session = "lobby";
  std::string csv;
  std::string scenario = "input";
  std::string viewers = "7";
  int edit_gap_ms = 33;
  std::string model;
  std::string viewer_token;
};

struct run_plan {
  int clients;
  int width;
  int height;
};

// --scenario edit: one run per size and viewer count, each with one editor more.
std::vector<run_plan> make_edit_plan(const options& o, bool size_given) {
  std::vector<run_plan> plan;
  for (const auto& size : split(size_given ? o.sizes : "640x360", ',')) {
    const auto [w, h] = parse_size(size);
    for (const auto& n : split(o.viewers, ',')) plan.push_back({1 + parse_int(n, 0, 255, "--viewers"), w, h});
  }
  if (plan.empty()) throw failure{"no runs: --viewers and --size must name at least one each"};
  return plan;
}

std::vector<run_plan> make_plan(const options& o) {
  std::vector<run_plan> plan;
  for (const auto& size : split(o.sizes, ',')) {
    const auto [w, h] = parse_size(size);
    for (const auto& n : split(o.clients, ',')) plan.push_back({parse_int(n, 1, 256, "--clients"), w, h});
  }
  // The issue's second target is about four small views; measure it unless the
  // user chose the runs.
  if (!o.plan_given) plan.push_back({4, 640, 360});
  if (plan.empty()) throw failure{"no runs: --clients and --size must name at least one each"};
  return plan;
}

input_kind parse_input(const std::string& s) {
  if (s == "key") return input_kind::key;
  if (s == "keys") return input_kind::keys;
  if (s == "look") return input_kind::look;
  throw failure{"--input: expected key, keys or look, got \"" + s + "\""};
}

// ---------------------------------------------------------------------------------
// One benchmark client.

struct run_config {
  endpoint where;
  int width = 1280;
  int height = 720;
  input_kind input = input_kind::key;
  std::string format = "jpeg";
  int quality = 75;
  int max_fps = 60;
  std::chrono::milliseconds gap{50};
  std::chrono::milliseconds input_timeout{2000};
  // --scenario edit: client 0 is the editor, the others are viewers.
  scenario_kind scenario = scenario_kind::input;
  std::chrono::milliseconds edit_gap{33};
  std::string model;  // the model the editor moves; empty: chosen from the scene
};

// What every client of one run shares; touched only on the run's one thread.
struct run_phase {
  bool measuring = false;
  bool stopping = false;
  clock_type::time_point measure_start{};
  clock_type::time_point measure_end{};  // set when measuring ends

  // Whether something that happened at `t` belongs to the measured seconds.
  bool in_window(clock_type::time_point t) const {
    return measure_start != clock_type::time_point{} && t >= measure_start && (measuring || t < measure_end);
  }
};

// What the clients of one --scenario edit run share; touched only on the run's
// one thread, lives as long as the run.
struct edit_log {
  std::string editor_id;                     // the editor's client_id, from its welcome
  std::string model_id;                      // the model it moves
  std::vector<clock_type::time_point> sent;  // when the editor sent each edit seq; {} if not an edit
  bool editing = false;                      // the editor sends edits while this is true
};

struct client_stats {
  std::vector<double> latencies_ms;
  std::uint64_t frames = 0;  // received while measuring
  std::uint64_t bytes = 0;
  std::uint64_t render_us = 0;
  std::uint64_t encode_us = 0;
  std::uint64_t timeouts = 0;
  std::uint64_t server_errors = 0;
  std::vector<std::string> notes;  // protocol problems and server errors, first few
  // --scenario edit, viewers: per edit sent while measuring, editor's send to the
  // first frame rendered after this viewer got "applied" (fresh), and to the first
  // frame that arrived after it (first).
  std::vector<double> fresh_ms;
  std::vector<double> first_ms;
  std::uint64_t applied = 0;     // "applied" of the editor's edits received while measuring
  std::uint64_t edits_sent = 0;  // the editor: edits sent while measuring
};

// --scenario edit: where the moved model is, and where each client looks at it from.

struct model_place {
  std::string id;
  double x = 0, y = 0, z = 0;
};

struct camera_pose {
  double x = 0, y = 0, z = 0, yaw = 0, pitch = 0;
};

constexpr double pi = 3.14159265358979323846;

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

// One WebSocket connection to the server, from connect to close; owned by its run.
class bench_client {
 public:
  // `edits` is the run's shared log in --scenario edit, null otherwise.
  bench_client(net::io_context& ioc, const run_config& cfg, run_phase& phase, int index, int count,
               edit_log* edits)
      : resolver_(ioc),
        ws_(ioc),
        input_timer_(ioc),
        cfg_(cfg),
        phase_(phase),
        rng_(unsigned(index) + 1),
        index_(index),
        count_(count),
        edits_(edits) {}

  void start() {
    resolver_.async_resolve(
        cfg_.where.host, cfg_.where.port,
        [this](beast::error_code ec, tcp::resolver::results_type r) { on_resolve(ec, r); });
  }

  // Stops sending input and closes the connection politely once queued writes are out.
  void close() {
    closing_ = true;
    ++timer_generation_;
    input_timer_.cancel();
    if (!open_) return force_close();
    if (!writing_) do_close();
  }

  void force_close() {
    closing_ = true;
    input_timer_.cancel();
    resolver_.cancel();
    beast::get_lowest_layer(ws_).close();
  }

  // In --scenario edit a client is ready once a frame from its camera has come and
  // its pick of the view's centre is answered.
  bool ready() const { return joined_ && frames_seen_ > 0 && (!edits_ || picked_); }

  bool is_editor() const { return edits_ && index_ == 0; }
  bool is_viewer() const { return edits_ && index_ > 0; }

  // The editor starts moving the model (the others ignore it), one edit every
  // edit_gap, until the log's `editing` goes false.
  void start_edits() {
    if (!is_editor() || closing_ || finished_) return;
    edits_start_ = next_edit_ = clock_type::now();
    arm_edit_timer();
  }
  // True once the connection is gone and no operation of this client is left.
  bool finished() const { return finished_; }
  const std::string& failure_text() const { return failure_; }
  const client_stats& stats() const { return stats_; }
  std::uint64_t frames_seen() const { return frames_seen_; }

 private:
  void fail(beast::error_code ec, const char* what) {
    if (ec == net::error::operation_aborted || ec == websocket::error::closed) return;
    if (closing_) return;  // Whatever happens while closing is not the server's fault.
    if (failure_.empty()) failure_ = std::string(what) + ": " + ec.message();
  }

  // The read loop (or the connect before it) ended: nothing more will arrive.
  void on_dead() {
    finished_ = true;
    ++timer_generation_;
    input_timer_.cancel();
  }

  void note(std::string text) {
    if (stats_.notes.size() < 8) stats_.notes.push_back(std::move(text));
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
    // Input messages are tiny; Nagle's algorithm would hold them back for an ack.
    beast::get_lowest_layer(ws_).socket().set_option(tcp::no_delay(true), ec);
    // The websocket stream has its own timeouts from here on.
    beast::get_lowest_layer(ws_).expires_never();
    ws_.set_option(websocket::stream_base::timeout::suggested(beast::role_type::client));
    ws_.set_option(websocket::stream_base::decorator(
        [](websocket::request_type& req) { req.set(beast::http::field::user_agent, "roomcast-latency"); }));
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
      do_read();  // Reads the close reply, then ends.
      return do_close();
    }
    const std::string& token = is_viewer() ? cfg_.where.viewer_token : cfg_.where.token;
    json::object hello{{"type", "hello"},
                       {"protocol", 1},
                       {"session", cfg_.where.session},
                       {"token", token},
                       {"name", is_viewer() ? "latency-bench-viewer" : "latency-bench"},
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
      on_text(std::string_view(static_cast<const char*>(buffer_.cdata().data()), buffer_.size()), now);
    buffer_.consume(buffer_.size());
    do_read();
  }

  void on_text(std::string_view text, clock_type::time_point now) {
    beast::error_code ec;
    json::value v = json::parse(text, ec);
    if (ec || !v.is_object()) return note("server sent a text message that is not a JSON object");
    const auto& o = v.as_object();
    const json::string* type =
        o.contains("type") && o.at("type").is_string() ? &o.at("type").as_string() : nullptr;
    if (!type) return note("server message without a \"type\"");
    if (*type == "welcome") {
      if (joined_) return note("second welcome");
      joined_ = true;
      const char* want_role = is_viewer() ? "viewer" : "editor";
      if (auto* role = o.if_contains("role"); !role || !role->is_string() || role->as_string() != want_role)
        note(std::string("welcome role is not \"") + want_role + "\" (" +
             (role ? json::serialize(*role) : std::string("absent")) + ")");
      json::object view{{"type", "view"},        {"width", cfg_.width},     {"height", cfg_.height},
                        {"format", cfg_.format}, {"quality", cfg_.quality}, {"max_fps", cfg_.max_fps}};
      send(json::serialize(view));
      if (edits_) on_edit_welcome(o);
    } else if (*type == "applied" && edits_) {
      on_applied(o, now);
    } else if (*type == "picked" && edits_) {
      picked_ = true;
      const auto* obj = o.if_contains("object");
      const auto* id = obj && obj->is_object() ? obj->as_object().if_contains("id") : nullptr;
      if (!id || !id->is_string() || id->as_string() != model_.id)
        note("the centre of the view shows " + (obj ? json::serialize(*obj) : std::string("nothing")) +
             ", not model " + model_.id + ": it may be hidden");
    } else if (*type == "error") {
      ++stats_.server_errors;
      note("server error: " + std::string(text.substr(0, 200)));
    }
  }

  void on_frame(const unsigned char* p, std::size_t size, clock_type::time_point now) {
    if (!joined_) note("binary frame before welcome");
    const std::optional<frame_header> parsed = parse_frame_header(p, size);
    if (!parsed) {
      note("binary message of " + std::to_string(size) + " bytes without an RCF1 header");
      return;
    }
    const frame_header& h = *parsed;
    checker_.check(h, p + frame_header_size, size - frame_header_size, seq_, cfg_.width, cfg_.height,
                   cfg_.format, [this](std::string text) { note(std::move(text)); });
    ++frames_seen_;
    if (!closing_) send(R"({"type":"ack","frame":)" + std::to_string(h.number) + "}");

    if (phase_.measuring) {
      ++stats_.frames;
      stats_.bytes += size;
      stats_.render_us += h.render_us;
      stats_.encode_us += h.encode_us;
    }
    if (edits_) return on_edit_frame(h, now);
    if (frames_seen_ == 1 && !closing_) return schedule_input();
    if (pending_ && h.seq >= seq_) {
      pending_ = false;
      if (phase_.measuring && sent_at_ >= phase_.measure_start)
        stats_.latencies_ms.push_back(std::chrono::duration<double, std::milli>(now - sent_at_).count());
      if (!closing_) schedule_input();
    }
  }

  // --scenario edit.

  // Every client finds the model in its welcome's scene and looks at it.
  void on_edit_welcome(const json::object& welcome) {
    const auto* scene = welcome.if_contains("scene");
    std::optional<model_place> m;
    if (scene && scene->is_object()) m = find_model(scene->as_object(), cfg_.model);
    if (!m) {
      if (failure_.empty())
        failure_ = cfg_.model.empty() ? "the welcome's scene has no model to move"
                                      : "the welcome's scene has no model \"" + cfg_.model + "\"";
      return close();
    }
    model_ = *m;
    if (is_editor()) {
      const auto* id = welcome.if_contains("client_id");
      edits_->editor_id = id && id->is_string() ? std::string(id->as_string()) : std::string();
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

  // A viewer notes when each of the editor's edits reached it; its next frames
  // turn that into samples. The editor counts its own.
  void on_applied(const json::object& o, clock_type::time_point now) {
    const auto* by = o.if_contains("by");
    const auto re = json_number(o.if_contains("re"));
    if (!by || !by->is_string() || by->as_string() != edits_->editor_id || !re) return;
    if (phase_.measuring) ++stats_.applied;
    if (is_viewer()) waiting_.push_back({std::uint32_t(*re), now, false});
  }

  void on_edit_frame(const frame_header& h, clock_type::time_point now) {
    if (closing_) return;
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
  void record(std::vector<double>& samples, std::uint32_t seq, clock_type::time_point now) {
    if (seq >= edits_->sent.size()) return;
    const auto sent = edits_->sent[seq];
    if (sent == clock_type::time_point{} || !phase_.in_window(sent)) return;
    samples.push_back(std::chrono::duration<double, std::milli>(now - sent).count());
  }

  void arm_edit_timer() {
    const std::uint64_t generation = ++timer_generation_;
    input_timer_.expires_at(next_edit_);
    input_timer_.async_wait([this, generation](beast::error_code ec) {
      if (!ec && generation == timer_generation_) on_edit_timer();
    });
  }

  // Moves the model along a circle of 0.25 m about where it stood, one turn in 2 s.
  void on_edit_timer() {
    if (closing_ || finished_ || !edits_->editing) return;
    const auto now = clock_type::now();
    const double turn = 2 * pi * std::chrono::duration<double>(now - edits_start_).count() / 2.0;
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

  // The next input goes out a random 0..gap ms after the frame that answered the last
  // one, so inputs land at random points of the server's render cycle.
  void schedule_input() {
    std::uniform_int_distribution<int> dist(0, int(cfg_.gap.count()));
    arm_timer(std::chrono::milliseconds(dist(rng_)));
  }

  void arm_timer(std::chrono::milliseconds after) {
    // A timer that already fired cannot be cancelled; the generation tells its
    // handler that it is stale.
    const std::uint64_t generation = ++timer_generation_;
    input_timer_.expires_after(after);
    input_timer_.async_wait([this, generation](beast::error_code ec) {
      if (!ec && generation == timer_generation_) on_input_timer();
    });
  }

  void on_input_timer() {
    if (closing_ || finished_) return;
    if (pending_) {
      if (phase_.measuring && sent_at_ >= phase_.measure_start) ++stats_.timeouts;
      pending_ = false;
    }
    send_input();
  }

  void send_input() {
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
      case input_kind::look:
        send(std::string(R"({"type":"look","dyaw":)") + (odd ? "0.5" : "-0.5") + R"(,"dpitch":0,"seq":)" +
             std::to_string(seq_) + "}");
        break;
    }
    sent_at_ = clock_type::now();
    pending_ = true;
    arm_timer(cfg_.input_timeout);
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

  tcp::resolver resolver_;
  websocket::stream<beast::tcp_stream> ws_;
  net::steady_timer input_timer_;
  const run_config& cfg_;
  run_phase& phase_;
  std::mt19937 rng_;
  beast::flat_buffer buffer_;
  std::deque<std::string> queue_;
  std::string host_header_;
  std::string failure_;
  client_stats stats_;
  bool open_ = false;
  bool joined_ = false;
  bool writing_ = false;
  bool closing_ = false;
  bool close_started_ = false;
  bool pending_ = false;
  bool finished_ = false;
  std::uint32_t seq_ = 0;
  frame_checker checker_;
  std::uint64_t frames_seen_ = 0;
  std::uint64_t timer_generation_ = 0;
  clock_type::time_point sent_at_{};

  // --scenario edit.
  struct waiting_edit {
    std::uint32_t seq;
    clock_type::time_point applied_at;  // when this client got the edit's "applied"
    bool first_seen;                    // a frame has arrived since
  };
  int index_;
  int count_;
  edit_log* edits_;
  model_place model_;
  std::uint32_t camera_seq_ = 0;
  bool camera_seen_ = false;
  bool picked_ = false;
  std::deque<waiting_edit> waiting_;
  clock_type::time_point edits_start_{};
  clock_type::time_point next_edit_{};
};

// ---------------------------------------------------------------------------------
// One run: N clients for warm-up + S seconds.

struct run_result {
  run_plan plan;
  double seconds = 0;
  std::size_t samples = 0;
  double p50_ms = 0, p99_ms = 0, max_ms = 0;
  double fps_mean = 0, fps_min = 0;
  double render_ms = 0, encode_ms = 0, kib_per_frame = 0;
  std::uint64_t timeouts = 0;
  std::uint64_t server_errors = 0;
  double server_cpu = -1;  // cores' worth of CPU the started server used; -1 unknown
  double bench_cpu = 0;    // the same for this benchmark
  double other_cpu = -1;   // the same for every other process of the machine
  std::vector<std::string> notes;
  std::vector<std::string> failures;
  // --scenario edit (plan.clients is the editor and the viewers).
  double editor_fps = 0;
  std::vector<double> viewer_fps;
  double edits_sent_per_s = 0, edits_applied_per_s = 0;
  std::size_t fresh_samples = 0, first_samples = 0;
  double fresh_p50_ms = 0, fresh_p99_ms = 0, fresh_max_ms = 0;
  double first_p50_ms = 0, first_p99_ms = 0;
  std::uint64_t missed = 0;  // viewer x edit pairs without a fresh frame before the end
  std::string model;         // the id of the moved model
};

run_result run_once(const run_plan& plan, const run_config& base, double warmup_s, double seconds_s,
                    pid_t server_pid) {
  run_config cfg = base;
  cfg.width = plan.width;
  cfg.height = plan.height;

  net::io_context ioc;
  run_phase phase;
  const bool edit = cfg.scenario == scenario_kind::edit;
  edit_log edits;
  std::vector<std::unique_ptr<bench_client>> clients;
  for (int i = 0; i < plan.clients; ++i)
    clients.push_back(
        std::make_unique<bench_client>(ioc, cfg, phase, i, plan.clients, edit ? &edits : nullptr));
  for (auto& c : clients) c->start();

  run_result result;
  result.plan = plan;
  net::steady_timer timer(ioc);
  const auto join_deadline = clock_type::now() + 15s;
  clock_type::time_point& measure_end = phase.measure_end;
  double server_cpu0 = -1, bench_cpu0 = 0, busy0 = -1;

  // Closes every client, then waits for them to finish; a server that never answers
  // the close must not hang the benchmark, so after 3 s the sockets are just closed.
  clock_type::time_point close_deadline{};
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
    phase.stopping = true;
    for (auto& c : clients) c->close();
    close_deadline = clock_type::now() + 3s;
    wait_closed();
  };
  auto start_measuring = [&] {
    phase.measuring = true;
    phase.measure_start = clock_type::now();
    if (server_pid > 0) server_cpu0 = process_cpu_seconds(server_pid);
    bench_cpu0 = process_cpu_seconds(::getpid());
    busy0 = machine_busy_seconds();
    timer.expires_after(
        std::chrono::duration_cast<clock_type::duration>(std::chrono::duration<double>(seconds_s)));
    timer.async_wait([&](beast::error_code ec) {
      if (ec) return;
      phase.measuring = false;
      measure_end = clock_type::now();
      const double wall = std::chrono::duration<double>(measure_end - phase.measure_start).count();
      if (server_pid > 0 && server_cpu0 >= 0) {
        const double now_cpu = process_cpu_seconds(server_pid);
        if (now_cpu >= 0) result.server_cpu = (now_cpu - server_cpu0) / wall;
      }
      result.bench_cpu = (process_cpu_seconds(::getpid()) - bench_cpu0) / wall;
      // What neither used is load from elsewhere, which makes the numbers worse.
      if (busy0 >= 0 && (server_pid <= 0 || result.server_cpu >= 0))
        result.other_cpu = std::max(0.0, (machine_busy_seconds() - busy0) / wall - result.bench_cpu -
                                             std::max(0.0, result.server_cpu));
      if (!edit) return close_all();
      // The last edits of the measured seconds still need their frames: stop
      // editing, then give the viewers a second to see them.
      edits.editing = false;
      timer.expires_after(1s);
      timer.async_wait([&](beast::error_code ec2) {
        if (!ec2) close_all();
      });
    });
  };
  // Poll until every client has joined and seen a frame, then warm up, then measure.
  std::function<void()> wait_joined = [&] {
    const bool all_ready = std::all_of(clients.begin(), clients.end(), [](auto& c) { return c->ready(); });
    const bool any_failed =
        std::any_of(clients.begin(), clients.end(), [](auto& c) { return !c->failure_text().empty(); });
    if (all_ready) {
      // The editor moves the model through the warm-up too, so that the measured
      // seconds start in the steady state.
      edits.editing = edit;
      for (auto& c : clients) c->start_edits();
      timer.expires_after(
          std::chrono::duration_cast<clock_type::duration>(std::chrono::duration<double>(warmup_s)));
      timer.async_wait([&](beast::error_code ec) {
        if (!ec) start_measuring();
      });
      return;
    }
    if (any_failed || clock_type::now() > join_deadline) {
      result.failures.push_back(any_failed ? "a client failed while joining"
                                           : "not every client joined and got a frame within 15 s");
      return close_all();
    }
    timer.expires_after(20ms);
    timer.async_wait([&](beast::error_code ec) {
      if (!ec) wait_joined();
    });
  };
  wait_joined();
  ioc.run();

  std::vector<double> all;
  std::vector<double> fps;
  std::uint64_t frames = 0, bytes = 0, render_us = 0, encode_us = 0;
  result.seconds = measure_end > phase.measure_start
                       ? std::chrono::duration<double>(measure_end - phase.measure_start).count()
                       : 0;
  for (std::size_t i = 0; i < clients.size(); ++i) {
    const auto& c = *clients[i];
    const auto& s = c.stats();
    all.insert(all.end(), s.latencies_ms.begin(), s.latencies_ms.end());
    if (result.seconds > 0) fps.push_back(double(s.frames) / result.seconds);
    frames += s.frames;
    bytes += s.bytes;
    render_us += s.render_us;
    encode_us += s.encode_us;
    result.timeouts += s.timeouts;
    result.server_errors += s.server_errors;
    for (const auto& n : s.notes) result.notes.push_back("client " + std::to_string(i) + ": " + n);
    if (!c.failure_text().empty())
      result.failures.push_back("client " + std::to_string(i) + ": " + c.failure_text() +
                                (c.ready() ? "" : " (before its first frame)"));
    else if (!c.ready())
      result.failures.push_back("client " + std::to_string(i) + ": never got welcome and a frame");
  }
  std::sort(all.begin(), all.end());
  result.samples = all.size();
  result.p50_ms = percentile(all, 0.50);
  result.p99_ms = percentile(all, 0.99);
  result.max_ms = all.empty() ? 0 : all.back();
  if (!fps.empty()) {
    double sum = 0;
    for (double f : fps) sum += f;
    result.fps_mean = sum / double(fps.size());
    result.fps_min = *std::min_element(fps.begin(), fps.end());
  }
  if (frames) {
    result.render_ms = double(render_us) / double(frames) / 1000.0;
    result.encode_ms = double(encode_us) / double(frames) / 1000.0;
    result.kib_per_frame = double(bytes) / double(frames) / 1024.0;
  }
  if (edit && result.seconds > 0) {
    std::vector<double> fresh, first;
    const auto& editor = clients[0]->stats();
    result.editor_fps = double(editor.frames) / result.seconds;
    result.model = edits.model_id;
    result.edits_sent_per_s = double(editor.edits_sent) / result.seconds;
    result.edits_applied_per_s = double(editor.applied) / result.seconds;
    for (std::size_t i = 1; i < clients.size(); ++i) {
      const auto& s = clients[i]->stats();
      result.viewer_fps.push_back(double(s.frames) / result.seconds);
      fresh.insert(fresh.end(), s.fresh_ms.begin(), s.fresh_ms.end());
      first.insert(first.end(), s.first_ms.begin(), s.first_ms.end());
      if (editor.edits_sent > s.fresh_ms.size()) result.missed += editor.edits_sent - s.fresh_ms.size();
    }
    std::sort(fresh.begin(), fresh.end());
    std::sort(first.begin(), first.end());
    result.samples = result.fresh_samples = fresh.size();
    result.first_samples = first.size();
    result.fresh_p50_ms = percentile(fresh, 0.50);
    result.fresh_p99_ms = percentile(fresh, 0.99);
    result.fresh_max_ms = fresh.empty() ? 0 : fresh.back();
    result.first_p50_ms = percentile(first, 0.50);
    result.first_p99_ms = percentile(first, 0.99);
    if (!result.viewer_fps.empty()) {
      double sum = 0;
      for (double f : result.viewer_fps) sum += f;
      result.fps_mean = sum / double(result.viewer_fps.size());
      result.fps_min = *std::min_element(result.viewer_fps.begin(), result.viewer_fps.end());
    } else {
      result.fps_mean = result.fps_min = 0;
    }
  }
  return result;
}

// ---------------------------------------------------------------------------------
// Output.

void print_table_header() {
  std::printf("%7s  %-9s  %7s  %7s  %7s  %7s  %8s  %7s  %9s  %9s  %9s  %8s  %7s  %9s  %9s\n", "clients",
              "size", "samples", "p50 ms", "p99 ms", "max ms", "fps mean", "fps min", "render ms",
              "encode ms", "KiB/frame", "timeouts", "srv cpu", "bench cpu", "other cpu");
}

void print_table_row(const run_result& r) {
  const std::string size = std::to_string(r.plan.width) + "x" + std::to_string(r.plan.height);
  const std::string server_cpu = r.server_cpu < 0 ? "-" : fmt("%.0f%%", 100 * r.server_cpu);
  const std::string other_cpu = r.other_cpu < 0 ? "-" : fmt("%.0f%%", 100 * r.other_cpu);
  std::printf(
      "%7d  %-9s  %7zu  %7.1f  %7.1f  %7.1f  %8.1f  %7.1f  %9.2f  %9.2f  %9.1f  %8llu  %7s  %8.0f%%  %9s\n",
      r.plan.clients, size.c_str(), r.samples, r.p50_ms, r.p99_ms, r.max_ms, r.fps_mean, r.fps_min,
      r.render_ms, r.encode_ms, r.kib_per_frame, static_cast<unsigned long long>(r.timeouts),
      server_cpu.c_str(), 100 * r.bench_cpu, other_cpu.c_str());
  std::fflush(stdout);
}

const char* csv_header =
    "clients,width,height,input,seconds,samples,p50_ms,p99_ms,max_ms,fps_mean,fps_min,render_ms,encode_ms,"
    "kib_per_frame,timeouts,server_errors,server_cpu,bench_cpu,other_cpu,notes,failures";

std::string csv_line(const run_result& r, const std::string& input) {
  std::ostringstream o;
  o << r.plan.clients << ',' << r.plan.width << ',' << r.plan.height << ',' << input << ','
    << fmt("%.2f", r.seconds) << ',' << r.samples << ',' << fmt("%.2f", r.p50_ms) << ','
    << fmt("%.2f", r.p99_ms) << ',' << fmt("%.2f", r.max_ms) << ',' << fmt("%.2f", r.fps_mean) << ','
    << fmt("%.2f", r.fps_min) << ',' << fmt("%.3f", r.render_ms) << ',' << fmt("%.3f", r.encode_ms) << ','
    << fmt("%.1f", r.kib_per_frame) << ',' << r.timeouts << ',' << r.server_errors << ','
    << (r.server_cpu < 0 ? std::string() : fmt("%.2f", r.server_cpu)) << ',' << fmt("%.2f", r.bench_cpu)
    << ',' << (r.other_cpu < 0 ? std::string() : fmt("%.2f", r.other_cpu)) << ',' << r.notes.size() << ','
    << r.failures.size();
  return o.str();
}

// --scenario edit.

void print_edit_table_header() {
  std::printf(
      "%7s  %-9s  %7s  %9s  %7s  %9s  %9s  %9s  %9s  %9s  %6s  %10s  %8s  %7s  %9s  %9s  %9s  %7s  %9s  "
      "%9s\n",
      "viewers", "size", "edits/s", "applied/s", "samples", "fresh p50", "fresh p99", "fresh max",
      "first p50", "first p99", "missed", "editor fps", "fps mean", "fps min", "render ms", "encode ms",
      "KiB/frame", "srv cpu", "bench cpu", "other cpu");
}

void print_edit_table_row(const run_result& r) {
  const std::string size = std::to_string(r.plan.width) + "x" + std::to_string(r.plan.height);
  const std::string server_cpu = r.server_cpu < 0 ? "-" : fmt("%.0f%%", 100 * r.server_cpu);
  const std::string other_cpu = r.other_cpu < 0 ? "-" : fmt("%.0f%%", 100 * r.other_cpu);
  std::printf(
      "%7d  %-9s  %7.1f  %9.1f  %7zu  %9.1f  %9.1f  %9.1f  %9.1f  %9.1f  %6llu  %10.1f  %8.1f  %7.1f  %9.2f  "
      "%9.2f  %9.1f  %7s  %8.0f%%  %9s\n",
      r.plan.clients - 1, size.c_str(), r.edits_sent_per_s, r.edits_applied_per_s, r.fresh_samples,
      r.fresh_p50_ms, r.fresh_p99_ms, r.fresh_max_ms, r.first_p50_ms, r.first_p99_ms,
      static_cast<unsigned long long>(r.missed), r.editor_fps, r.fps_mean, r.fps_min, r.render_ms,
      r.encode_ms, r.kib_per_frame, server_cpu.c_str(), 100 * r.bench_cpu, other_cpu.c_str());
  std::fflush(stdout);
}

std::string viewer_fps_list(const run_result& r) {
  std::string out;
  for (double f : r.viewer_fps) out += (out.empty() ? "" : " ") + fmt("%.1f", f);
  return out;
}

const char* edit_csv_header =
    "scenario,viewers,width,height,seconds,edit_gap_ms,edits_per_s,applied_per_s,fresh_samples,fresh_p50_ms,"
    "fresh_p99_ms,fresh_max_ms,first_samples,first_p50_ms,first_p99_ms,missed,editor_fps,viewer_fps_mean,"
    "viewer_fps_min,viewer_fps,render_ms,encode_ms,kib_per_frame,server_errors,server_cpu,bench_cpu,"
    "other_cpu,notes,failures";

std::string edit_csv_line(const run_result& r, int edit_gap_ms) {
  std::ostringstream o;
  o << "edit," << r.plan.clients - 1 << ',' << r.plan.width << ',' << r.plan.height << ','
    << fmt("%.2f", r.seconds) << ',' << edit_gap_ms << ',' << fmt("%.2f", r.edits_sent_per_s) << ','
    << fmt("%.2f", r.edits_applied_per_s) << ',' << r.fresh_samples << ',' << fmt("%.2f", r.fresh_p50_ms)
    << ',' << fmt("%.2f", r.fresh_p99_ms) << ',' << fmt("%.2f", r.fresh_max_ms) << ',' << r.first_samples
    << ',' << fmt("%.2f", r.first_p50_ms) << ',' << fmt("%.2f", r.first_p99_ms) << ',' << r.missed << ','
    << fmt("%.2f", r.editor_fps) << ',' << fmt("%.2f", r.fps_mean) << ',' << fmt("%.2f", r.fps_min) << ','
    << viewer_fps_list(r) << ',' << fmt("%.3f", r.render_ms) << ',' << fmt("%.3f", r.encode_ms) << ','
    << fmt("%.1f", r.kib_per_frame) << ',' << r.server_errors << ','
    << (r.server_cpu < 0 ? std::string() : fmt("%.2f", r.server_cpu)) << ',' << fmt("%.2f", r.bench_cpu)
    << ',' << (r.other_cpu < 0 ? std::string() : fmt("%.2f", r.other_cpu)) << ',' << r.notes.size() << ','
    << r.failures.size();
  return o.str();
}

// The issue's targets, checked against the runs that measured them.
void print_targets(const std::vector<run_result>& results) {
  std::printf("\ntargets (issue):\n");
  bool any = false;
  for (const auto& r : results) {
    if (r.plan.clients == 1 && r.plan.width == 1280 && r.plan.height == 720 && r.samples) {
      std::printf("  1 client 1280x720: p50 %.1f ms <= 30: %s; p99 %.1f ms <= 60: %s\n", r.p50_ms,
                  r.p50_ms <= 30 ? "yes" : "NO", r.p99_ms, r.p99_ms <= 60 ? "yes" : "NO");
      any = true;
    }
    if (r.plan.clients == 4 && r.plan.width == 640 && r.plan.height == 360 && r.seconds > 0) {
      std::printf("  4 clients 640x360: slowest client %.1f fps >= 30: %s\n", r.fps_min,
                  r.fps_min >= 30 ? "yes" : "NO");
      any = true;
    }
  }
  if (!any) std::printf("  (no run of 1 client at 1280x720 or 4 clients at 640x360)\n");
}

// --scenario edit: the runs of `plan`, their table and CSV lines.
int run_edit_scenario(const options& o, const run_config& cfg, const std::vector<run_plan>& plan,
                      server_process* server) {
  std::printf(
      "ws://%s:%s%s session %s; 1 editor moving %s every %d ms, viewers with the viewer token; view %s q%d "
      "max_fps %d; %.0f s warm-up + %g s per run; %u cores\n\n",
      cfg.where.host.c_str(), cfg.where.port.c_str(), cfg.where.path.c_str(), cfg.where.session.c_str(),
      cfg.model.empty() ? "the first non-shell model" : cfg.model.c_str(), o.edit_gap_ms, cfg.format.c_str(),
      cfg.quality, cfg.max_fps, o.warmup, o.seconds, std::thread::hardware_concurrency());
  print_edit_table_header();
  std::vector<run_result> results;
  for (const auto& p : plan) {
    if (server && !server->running())
      throw failure{"the server exited; its output:\n" + server->tail_of_log()};
    results.push_back(run_once(p, cfg, o.warmup, o.seconds, server ? server->pid() : 0));
    print_edit_table_row(results.back());
    std::this_thread::sleep_for(500ms);
  }
  std::printf("\nframes per second of each viewer:\n");
  for (const auto& r : results)
    std::printf("  %d viewers %dx%d (moving model %s): %s\n", r.plan.clients - 1, r.plan.width, r.plan.height,
                r.model.c_str(), viewer_fps_list(r).c_str());

  bool any_notes = false;
  for (const auto& r : results) {
    if (r.notes.empty() && r.failures.empty() && !r.server_errors) continue;
    if (!any_notes) std::printf("\nnotes (client 0 is the editor):\n");
    any_notes = true;
    std::printf("  %d viewers %dx%d:\n", r.plan.clients - 1, r.plan.width, r.plan.height);
    for (const auto& f : r.failures) std::printf("    FAILED %s\n", f.c_str());
    for (const auto& n : r.notes) std::printf("    %s\n", n.c_str());
  }

  std::printf("\n%s\n", edit_csv_header);
  std::ofstream csv;
  if (!o.csv.empty()) {
    // A file holding the other scenario's lines gets this header again first.
    std::string first_line;
    if (std::ifstream in(o.csv); in) std::getline(in, first_line);
    csv.open(o.csv, std::ios::app);
    if (first_line != edit_csv_header) csv << edit_csv_header << "\n";
  }
  for (const auto& r : results) {
    std::printf("%s\n", edit_csv_line(r, o.edit_gap_ms).c_str());
    if (csv) csv << edit_csv_line(r, o.edit_gap_ms) << "\n";
  }

  const bool measured = std::any_of(results.begin(), results.end(), [](auto& r) {
    return r.editor_fps > 0 && (r.plan.clients == 1 || r.fresh_samples > 0);
  });
  if (server && !server->running()) {
    std::fprintf(stderr, "roomcast-latency: the server exited during the runs; its output:\n%s",
                 server->tail_of_log().c_str());
    return 1;
  }
  return measured ? 0 : 1;
}

int run(int argc, char** argv) {
  options o;
  CLI::App app{"roomcast-latency: input-to-frame latency and frames per second of a roomcast server"};
  auto* clients_opt =
      app.add_option("--clients", o.clients, "comma-separated client counts (default 1,2,4,8)");
  auto* size_opt = app.add_option("--size", o.sizes, "comma-separated view sizes WxH (default 1280x720)");
  app.add_option("--seconds", o.seconds, "measured seconds per run (default 10)")
      ->check(CLI::Range(0.5, 3600.0));
  app.add_option("--warmup", o.warmup, "unmeasured seconds before each run (default 1)")
      ->check(CLI::Range(0.0, 60.0));
  app.add_option("--input", o.input,
                 "input message: key (KeyJ/KeyL held alternately), keys, or look (default key)");
  app.add_option("--gap", o.gap_ms, "max random pause in ms before the next input (default 50)")
      ->check(CLI::Range(0, 10000));
  app.add_option("--timeout-ms", o.timeout_ms,
                 "an input unanswered this long counts as a timeout (default 2000)")
      ->check(CLI::Range(50, 60000));
  app.add_option("--format", o.format, "frame format: jpeg or png (default jpeg)")
      ->check(CLI::IsMember({"jpeg", "png"}));
  app.add_option("--quality", o.quality, "JPEG quality (default 75)")->check(CLI::Range(1, 100));
  app.add_option("--max-fps", o.max_fps, "max_fps asked in the view message (default 60)")
      ->check(CLI::Range(1, 120));
  app.add_option("--server", o.server,
                 "roomcast binary to start (default: found beside this build, build/release, build/server)");
  app.add_option("--levels", o.levels, "levels folder for the started server")->capture_default_str();
  app.add_option("--level", o.level, "level to start with (default \"default\")");
  app.add_option("--web", o.web, "web folder for the started server")->capture_default_str();
  app.add_option("--server-threads", o.server_threads, "--threads for the started server");
  app.add_option("--server-log", o.server_log,
                 "where the started server's output goes (default /tmp/roomcast-latency-PID.log)");
  app.add_option("--url", o.url, "use a running server: ws://127.0.0.1:PORT/ws (with --token)");
  app.add_option("--token", o.token, "editor token (with --url; for a started server, passed as --token)");
  app.add_option("--session", o.session, "session to join with --url (default lobby)");
  app.add_option("--csv", o.csv, "also append the CSV lines to this file");
  app.add_option("--scenario", o.scenario,
                 "input: N editors each timing its own input (default); edit: 1 editor moving a model, "
                 "--viewers watching")
      ->check(CLI::IsMember({"input", "edit"}));
  app.add_option("--viewers", o.viewers, "--scenario edit: comma-separated viewer counts (default 7)");
  app.add_option("--edit-gap", o.edit_gap_ms, "--scenario edit: ms between the editor's edits (default 33)")
      ->check(CLI::Range(1, 10000));
  app.add_option("--model", o.model,
                 "--scenario edit: id of the model to move (default: the first whose pivot is not origin)");
  app.add_option("--viewer-token", o.viewer_token,
                 "--scenario edit with --url: the viewer token (a started server prints it)");
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    return app.exit(e);
  }
  o.plan_given = clients_opt->count() > 0 || size_opt->count() > 0;
  const bool edit = o.scenario == "edit";

  try {
    const std::vector<run_plan> plan = edit ? make_edit_plan(o, size_opt->count() > 0) : make_plan(o);
    run_config cfg;
    cfg.scenario = edit ? scenario_kind::edit : scenario_kind::input;
    cfg.edit_gap = std::chrono::milliseconds(o.edit_gap_ms);
    cfg.model = o.model;
    cfg.input = parse_input(o.input);
    cfg.format = o.format;
    cfg.quality = o.quality;
    cfg.max_fps = o.max_fps;
    cfg.gap = std::chrono::milliseconds(o.gap_ms);
    cfg.input_timeout = std::chrono::milliseconds(o.timeout_ms);

    std::unique_ptr<server_process> server;
    std::string server_note;
    if (!o.url.empty()) {
      cfg.where = parse_ws_url(o.url);
      cfg.where.token = o.token;
      cfg.where.viewer_token = o.viewer_token;
      cfg.where.session = o.session;
      server_note = "server at " + o.url;
    } else {
      const std::string binary =
          o.server.empty() ? find_server_binary("build it or pass --server PATH (or --url)") : o.server;
      const std::string port = std::to_string(free_loopback_port());
      std::vector<std::string> args{"--host", "127.0.0.1", "--port", port,    "--levels",
                                    o.levels, "--level",   o.level,  "--web", o.web};
      if (!o.token.empty()) args.insert(args.end(), {"--token", o.token});
      if (o.server_threads) args.insert(args.end(), {"--threads", std::to_string(*o.server_threads)});
      const std::string log = o.server_log.empty()
                                  ? "/tmp/roomcast-latency-" + std::to_string(::getpid()) + ".log"
                                  : o.server_log;
      server = std::make_unique<server_process>(binary, args, log);
      cfg.where = server->wait_ready(30s);
      server_note = "started " + binary + " (pid " + std::to_string(server->pid()) + ", log " + log + ")";
    }

    std::printf("roomcast-latency: %s\n", server_note.c_str());
    if (edit) {
      const bool viewers_wanted =
          std::any_of(plan.begin(), plan.end(), [](auto& p) { return p.clients > 1; });
      if (viewers_wanted && cfg.where.viewer_token.empty())
        throw failure{"--scenario edit needs the viewer token: the server printed no \"viewer link:\"" +
                      std::string(o.url.empty() ? "" : " (pass --viewer-token with --url)")};
      return run_edit_scenario(o, cfg, plan, server.get());
    }
    std::printf(
        "ws://%s:%s%s session %s; input %s, gap 0..%d ms; view %s q%d max_fps %d; %.0f s warm-up + %g s per "
        "run; %u cores\n\n",
        cfg.where.host.c_str(), cfg.where.port.c_str(), cfg.where.path.c_str(), cfg.where.session.c_str(),
        o.input.c_str(), o.gap_ms, o.format.c_str(), o.quality, o.max_fps, o.warmup, o.seconds,
        std::thread::hardware_concurrency());
    print_table_header();

    std::vector<run_result> results;
    for (const auto& p : plan) {
      if (server && !server->running())
        throw failure{"the server exited; its output:\n" + server->tail_of_log()};
      results.push_back(run_once(p, cfg, o.warmup, o.seconds, server ? server->pid() : 0));
      print_table_row(results.back());
      // Let the server see the old connections go before the next run joins.
      std::this_thread::sleep_for(500ms);
    }

    bool any_notes = false;
    for (const auto& r : results) {
      if (r.notes.empty() && r.failures.empty() && !r.server_errors) continue;
      if (!any_notes) std::printf("\nnotes:\n");
      any_notes = true;
      std::printf("  %d clients %dx%d:\n", r.plan.clients, r.plan.width, r.plan.height);
      for (const auto& f : r.failures) std::printf("    FAILED %s\n", f.c_str());
      for (const auto& n : r.notes) std::printf("    %s\n", n.c_str());
    }

    std::printf("\n%s\n", csv_header);
    std::ofstream csv;
    if (!o.csv.empty()) {
      const bool fresh = !fs::exists(o.csv) || fs::file_size(o.csv) == 0;
      csv.open(o.csv, std::ios::app);
      if (fresh) csv << csv_header << "\n";
    }
    for (const auto& r : results) {
      std::printf("%s\n", csv_line(r, o.input).c_str());
      if (csv) csv << csv_line(r, o.input) << "\n";
    }
    print_targets(results);

    const bool measured = std::any_of(results.begin(), results.end(), [](auto& r) { return r.samples > 0; });
    if (server && !server->running()) {
      std::fprintf(stderr, "roomcast-latency: the server exited during the runs; its output:\n%s",
                   server->tail_of_log().c_str());
      return 1;
    }
    return measured ? 0 : 1;
  } catch (const failure& f) {
    std::fprintf(stderr, "roomcast-latency: %s\n", f.message.c_str());
    return 2;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "roomcast-latency: %s\n", e.what());
    return 2;
  }
}

}  // namespace
}  // namespace roomcast::bench

int main(int argc, char** argv) {
  return roomcast::bench::run(argc, argv);
}
