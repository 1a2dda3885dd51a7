#pragma once

// One client of roomcast-soak: a walker or an editor. Walkers hold W and turn now
// and then (keys held for a while, or mouse looks), and turn back toward the
// middle of the level when they leave it, reading where they are from presence.
// Editors send random valid edits at about --edit-rate a second. Every client
// keeps the stream of "applied" it saw, to be held against everyone else's.

#include <chrono>
#include <cstddef>
#include <cstdint>
#include <map>
#include <optional>
#include <random>
#include <set>
#include <string>
#include <vector>

#include <boost/asio.hpp>
#include <boost/json.hpp>

#include "bench/soak/soak_edits.hpp"
#include "bench/soak/soak_level.hpp"
#include "bench/support/ws_client.hpp"

namespace roomcast::bench::soak {

enum class client_role { walker, editor };

struct soak_config : client_config {
  double edit_rate = 20;
  unsigned seed = 1;
};

// What every client of the soak shares; touched only on the one thread.
struct soak_phase {
  bool measuring = false;  // frames count
  clock_type::time_point start{};
  clock_type::time_point end{};
};

struct client_stats {
  frame_totals frames;                          // while measuring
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
  std::uint64_t steered_back = 0;  // times it turned back toward the middle
};

class soak_client : public ws_client {
 public:
  soak_client(boost::asio::io_context& ioc, const soak_config& cfg, soak_phase& phase, client_role role,
              int index, bool editor_token);

  // Starts walking or editing, once every client is ready.
  void go();
  // Stops walking or editing: the keys are let go, no more edits go out.
  void halt();

  // Every edit sent has had its answer.
  bool settled() const { return outstanding_.empty(); }
  const client_stats& stats() const { return stats_; }
  client_role role() const { return role_; }
  bool editor_token() const { return editor_token_; }
  const std::string& client_id() const { return client_id_; }
  const boost::json::object& scene() const { return scene_; }
  std::string name() const;

  // The end of the soak: edits still unanswered.
  void count_unanswered() { stats_.unanswered = outstanding_.size(); }
  void set_level(const level_box& box, const level_assets& assets);

 private:
  void on_welcome(const boost::json::object& o, clock_type::time_point now) override;
  void on_message(const std::string& type, const boost::json::object& o, std::string_view text,
                  clock_type::time_point now) override;
  void on_frame(const server::frame_header& h, std::size_t size, clock_type::time_point now) override;
  void on_applied(const boost::json::object& o);
  void on_error(const boost::json::object& o, std::string_view text);
  void on_presence(const boost::json::object& o);
  void read_camera(const boost::json::object& cam);

  // Walking.
  enum class gait { walk, turn, look, run, pause, steer };
  void arm_walk_timer(std::chrono::milliseconds after);
  void on_walk_tick();
  void steer(clock_type::time_point now);
  void choose_gait(clock_type::time_point now);
  std::set<std::string> keys_of_gait() const;
  void send_look();
  void send_keys();
  // A random time of lo..hi seconds.
  clock_type::duration lasting(double lo, double hi);
  // The yaw that looks at the middle of the box: forward is (-sin yaw, -cos yaw).
  double yaw_to_middle() const;

  // Editing.
  void arm_edit_timer();
  void on_edit_timer();
  void send_edit(boost::json::object op);
  // Marks edit `seq` answered; false if it was not outstanding.
  bool answer(std::uint32_t seq);

  const soak_config& cfg_;
  soak_phase& phase_;
  const client_role role_;
  const int index_;
  const bool editor_token_;
  std::mt19937 rng_;
  std::string client_id_;
  boost::json::object scene_;
  client_stats stats_;
  bool halted_ = false;
  level_box box_;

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
  edit_chooser edits_{rng_};
  clock_type::time_point next_edit_{};
  std::map<std::uint32_t, std::string> outstanding_;  // seq -> op, until answered
  int undos_in_flight_ = 0;
};

}  // namespace roomcast::bench::soak
