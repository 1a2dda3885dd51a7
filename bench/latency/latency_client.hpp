#pragma once

// One client of roomcast-latency. With --scenario input it times its own input:
// it sends one input message with a new "seq" and waits for the first frame whose
// header says that input was applied. With --scenario edit client 0 is the editor,
// moving a model, and the others are viewers timing when each edit reaches them.

#include <chrono>
#include <cstddef>
#include <cstdint>
#include <deque>
#include <random>
#include <string>
#include <vector>

#include <boost/asio.hpp>
#include <boost/json.hpp>

#include "bench/latency/frame_quality.hpp"
#include "bench/support/ws_client.hpp"

namespace roomcast::bench::latency {

// press: a step, KeyW (then KeyS, and so on) held from the input until the
// frame that answers it; then the view stands still until the next input.
enum class input_kind { key, keys, look, none, press };
enum class scenario_kind { input, edit };

struct run_config : client_config {
  input_kind input = input_kind::key;
  std::chrono::milliseconds gap{50};
  std::chrono::milliseconds min_gap{0};  // the pause before the next input is min_gap..gap
  std::chrono::milliseconds input_timeout{2000};
  // --scenario edit: client 0 is the editor, the others are viewers.
  scenario_kind scenario = scenario_kind::input;
  std::chrono::milliseconds edit_gap{33};
  std::string model;  // the model the editor moves; empty: chosen from the scene
  // --scenario input: the move mode each client asks for after its welcome
  // ("walk" or "fly"); empty: the server's default (walk).
  std::string mode;
  // When set, each "stream" message is appended to this file as a line of
  // wall-clock milliseconds since the epoch and the message (bench/latency/remote.sh
  // reads when the bitrate followed a change of the link).
  std::string stream_log;
  // --ssim N: client 0 keeps its frames, and every Nth measured one is compared
  // with a render of `ssim_level` after the run (0: off).
  int ssim_every = 0;
  std::string ssim_level;
};

// What every client of one run shares; touched only on the run's one thread.
struct run_phase {
  bool measuring = false;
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
  std::vector<double> answer_bytes;  // the size of each frame that answered an input
  frame_totals frames;               // received while measuring
  std::uint64_t timeouts = 0;
  std::uint64_t server_errors = 0;
  // --scenario edit, viewers: per edit sent while measuring, editor's send to the
  // first frame rendered after this viewer got "applied" (fresh), and to the first
  // frame that arrived after it (first).
  std::vector<double> fresh_ms;
  std::vector<double> first_ms;
  std::uint64_t applied = 0;     // "applied" of the editor's edits received while measuring
  std::uint64_t edits_sent = 0;  // the editor: edits sent while measuring
  // --ssim, client 0: every frame from the first, in order.
  std::vector<kept_frame> kept;
  std::size_t kept_bytes = 0;
};

// --scenario edit: where the moved model is.
struct model_place {
  std::string id;
  double x = 0, y = 0, z = 0;
};

class latency_client : public ws_client {
 public:
  // `edits` is the run's shared log in --scenario edit, null otherwise.
  latency_client(boost::asio::io_context& ioc, const run_config& cfg, run_phase& phase, int index, int count,
                 edit_log* edits);

  // In --scenario edit a client is ready once a frame from its camera has come and
  // its pick of the view's centre is answered.
  bool ready() const override { return ws_client::ready() && (!edits_ || picked_); }

  // The editor starts moving the model (the others ignore it), one edit every
  // edit_gap, until the log's `editing` goes false.
  void start_edits();
  const client_stats& stats() const { return stats_; }

 private:
  bool is_editor() const { return edits_ && index_ == 0; }
  bool is_viewer() const { return edits_ && index_ > 0; }

  void on_welcome(const boost::json::object& welcome, clock_type::time_point now) override;
  void log_stream(std::string_view text);
  void on_message(const std::string& type, const boost::json::object& o, std::string_view text,
                  clock_type::time_point now) override;
  void on_frame(const server::frame_header& h, std::size_t size, clock_type::time_point now) override;
  void on_image(const server::frame_header& h, std::span<const std::uint8_t> image) override;

  // --scenario input.
  void schedule_input();
  void on_input_timer();
  void send_input();

  // --scenario edit.
  void on_edit_welcome(const boost::json::object& welcome);
  void on_picked(const boost::json::object& o);
  void on_applied(const boost::json::object& o, clock_type::time_point now);
  void on_edit_frame(const server::frame_header& h, clock_type::time_point now);
  void record(std::vector<double>& samples, std::uint32_t seq, clock_type::time_point now);
  void arm_edit_timer();
  void on_edit_timer();

  const run_config& cfg_;
  run_phase& phase_;
  std::mt19937 rng_;
  client_stats stats_;
  bool pending_ = false;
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

}  // namespace roomcast::bench::latency
