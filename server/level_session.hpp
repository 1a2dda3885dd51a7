#pragma once

#include <chrono>
#include <cstdint>
#include <functional>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include <boost/asio/io_context.hpp>
#include <boost/asio/steady_timer.hpp>
#include <boost/asio/strand.hpp>
#include <boost/json/array.hpp>

#include "server/level.hpp"
#include "server/metrics.hpp"
#include "server/scene_snapshot.hpp"
#include "server/session_client.hpp"
#include "server/sprite_motion.hpp"
#include "server/tokens.hpp"

namespace roomcast::server {

// One shared session: the level, its current scene snapshot, the moving
// sprites and the participants. Its state lives on its own strand; every
// public function posts there and may be called from any thread. Lives as
// long as the server; participants are held weakly.
class level_session : public std::enable_shared_from_this<level_session> {
 public:
  using clock = std::chrono::steady_clock;

  struct participant_info {
    std::string name;
    participant_role role = participant_role::viewer;
    std::weak_ptr<session_client> client;
  };
  struct joined {
    std::string client_id;
    std::shared_ptr<const std::string> welcome;  // the whole welcome message
    std::shared_ptr<const scene_snapshot> scene;
    camera_doc camera;  // the spawn
  };

  level_session(boost::asio::io_context& ioc, std::string name, level_doc level, render::scene scene,
                metrics& stats);
  ~level_session();

  const std::string& name() const { return name_; }

  void start();  // sets the sprites walking
  void stop();   // stops the timers and disconnects everyone ("going away")

  // Adds a participant; `done` runs on the session's strand (post from there),
  // then everyone, the newcomer included, gets a presence message.
  void join(participant_info who, std::optional<std::uint32_t> re, std::function<void(joined)> done);
  void leave(std::string client_id);
  void update_camera(std::string client_id, camera_doc camera);
  // An unknown id is answered with not_found and changes nothing.
  void select(std::string client_id, std::optional<std::string> id, std::optional<std::uint32_t> re);

 private:
  struct participant {
    std::string id, name, color;
    participant_role role;
    camera_doc camera;
    std::optional<std::string> selection;
    std::weak_ptr<session_client> client;
  };

  participant* find(const std::string& id);
  bool has_object(const std::string& id) const;
  std::string pick_color() const;
  boost::json::array participants_json() const;
  std::string presence_message() const;
  void broadcast_presence();
  void schedule_presence();
  void on_presence_timer(boost::system::error_code ec);
  void do_sprite_tick();
  void on_sprite_timer(boost::system::error_code ec);
  void publish_scene();

  boost::asio::strand<boost::asio::io_context::executor_type> strand_;
  std::string name_;
  level_doc level_;
  metrics& stats_;
  std::shared_ptr<const scene_snapshot> snapshot_;
  std::vector<sprite_track> tracks_;
  std::vector<participant> participants_;
  std::uint64_t next_client_ = 1;
  bool stopped_ = false;

  boost::asio::steady_timer sprite_timer_;
  clock::time_point last_sprite_tick_;
  bool sprites_running_ = false;

  boost::asio::steady_timer presence_timer_;
  clock::time_point last_presence_{};
  bool presence_pending_ = false;
};

}  // namespace roomcast::server
