#pragma once

#include <atomic>
#include <chrono>
#include <cstdint>
#include <filesystem>
#include <memory>
#include <mutex>
#include <optional>
#include <string>
#include <thread>
#include <vector>

#include <boost/asio/executor_work_guard.hpp>
#include <boost/asio/io_context.hpp>
#include <boost/asio/signal_set.hpp>
#include <boost/asio/steady_timer.hpp>

#include "common/result.hpp"
#include "level/asset_store.hpp"
#include "level/asset_upload.hpp"
#include "level/level_files.hpp"
#include "server/net/net_state.hpp"
#include "server/session/protocol.hpp"
#include "server/session/server_state.hpp"
#include "server/session/thumbnails.hpp"

namespace roomcast::server {

class listener;
class tls_files;

struct server_options {
  std::string host = "127.0.0.1";
  std::uint16_t port = 8080;  // 0 picks a free one
  std::filesystem::path levels_dir;
  std::string level = "default";  // levels_dir/<level>.json (or a .json/.obj file name)
  std::filesystem::path web_dir;
  int render_threads = 0;    // 0: every core
  int io_threads = 0;        // 0: a few, by the core count
  std::string editor_token;  // of the first session; empty: random
  std::string admin_token;   // creates and lists sessions; empty: random
  std::string session = "lobby";
  view_settings default_view;
  std::vector<std::string> allowed_origins;  // pages elsewhere that may open sessions
  // Per client, on average; twice as many in a burst. A page walking with
  // mouse look and acking 60 frames a second sends about 200.
  double messages_per_second = 300;
  std::size_t max_clients_per_session = 64;
  std::size_t max_sessions = 32;
  // Where sessions keep their state (session_store) and are recovered from
  // at start; empty: edits live in memory only.
  std::filesystem::path state_dir;
  std::size_t snapshot_every = 1000;  // journal records between snapshots
  bool handle_signals = false;        // stop on SIGINT and SIGTERM
  // How long an edit lock lasts without an edit or a renewal by its holder.
  std::chrono::milliseconds lock_idle{5000};
  // A client text message (docs/protocol.md: 64 KiB); a larger one closes with 1009.
  std::size_t max_message_bytes = 64 * 1024;
  // The largest view a client may ask for (hello, view), at most the protocol's (docs/protocol.md).
  int max_view_width = roomcast::server::max_view_width;
  int max_view_height = roomcast::server::max_view_height;
  // Frames sent to a client and not yet acked; then it waits (latest frame wins).
  std::uint32_t max_unacked_frames = 2;
  // The most frames in flight to one client once its acks have measured the
  // link (the window starts at max_unacked_frames; see send_window).
  std::uint32_t max_send_window = 16;
  bool video = true;  // the H.264 stream for clients that decode it; off: JPEG for all
  // Video frames at half the view's size while the server cannot render them
  // at the view's frame rate (render_load); off: frames come later instead.
  bool half_size_under_load = true;
  std::uint64_t max_upload_bytes = level::default_max_upload_bytes;  // POST /api/assets
  std::uint64_t max_asset_triangles = 8'000'000;                     // one OBJ file
  // Every model of a level together (a mesh counts once per model using it).
  std::uint64_t max_level_triangles = 16'000'000;
  // HTTPS and WSS on the port (PEM files, the chain after the certificate);
  // both empty: plain HTTP. SIGHUP reads them again when handle_signals.
  std::filesystem::path tls_cert, tls_key;
  // The address people reach the server by (see net_state::public_url);
  // empty: links name the address each request came to.
  std::string public_url;
  // Reverse proxies whose X-Forwarded-Proto and X-Forwarded-Host count.
  std::vector<std::string> trusted_proxies;
  // Fleet mode (docs/scale-out.md): the Redis that holds every session's
  // state ("redis://HOST:PORT"); empty: the server runs alone.
  std::string redis;
  // How long start() waits for that Redis to answer PING (a fleet's parts
  // start in any order); 0: one try.
  int redis_wait_seconds = 30;
  // This server's name among several behind one proxy (docs/scale-out.md), in
  // welcome, /metrics and GET /api/sessions; empty: the machine's host name.
  std::string node_id;
};

// The whole server: the level session, the render pool, the listener and the
// I/O threads. start() loads the level and listens; stop() (from any thread,
// a signal, or the destructor) closes every client with "going away" and
// lets the I/O threads finish; wait() returns when they have.
class server {
 public:
  explicit server(server_options options);
  ~server();
  server(const server&) = delete;
  server& operator=(const server&) = delete;

  result<bool> start();
  void stop();
  void wait();

  std::uint16_t port() const { return port_; }
  // Where the server listens, as bound: http://0.0.0.0:8080.
  std::string listen_url() const;
  // What printed links start with: --public-url, else the listening address
  // with a name others can use in place of 0.0.0.0 (link_host()).
  std::string base_url() const;
  // The host printed links name when the server listens on every address
  // (0.0.0.0 or ::): the machine's name if it resolves, else 127.0.0.1;
  // otherwise --host itself.
  std::string link_host() const;
  bool encrypted() const { return tls_ != nullptr; }
  // The link a user shares: base_url()/?session=...#token=...
  std::string link(const std::string& token) const;
  // The first session's tokens (they change when an editor regenerates them).
  std::string editor_token() const;
  std::string viewer_token() const;
  const std::string& admin_token() const { return net_.admin_token; }
  const std::string& session_name() const { return options_.session; }
  // --node-id, or the machine's host name when it was not given.
  const std::string& node_id() const { return state_.node_id; }
  const metrics& stats() const { return state_.stats; }

 private:
  // The steps of start(): options refused with a message naming the flag
  // (the network's: --public-url normalized, TLS files loaded);
  // the first session recovered or opened on --level; what every connection
  // reads; the listening socket.
  result<bool> check_options() const;
  result<bool> open_first_session();
  void share_settings();
  result<bool> listen();
  result<bool> check_net_options();
  void wait_for_signal();
  void poll_stopped();
  std::variant<std::shared_ptr<level_session>, session_refusal> create_session(
      std::string level, std::optional<std::string> name);
  result<std::shared_ptr<level_session>> load_session(const std::string& session,
                                                      const level::level_location& where, token_pair tokens,
                                                      error_kind& code);
  result<std::shared_ptr<level_session>> recover_session(const std::filesystem::path& dir);
  // A session built from its stored state (a session folder's, or the
  // fleet's): the journal replayed onto the snapshot.
  struct rebuilt {
    std::shared_ptr<level_session> session;
    std::uint64_t op_seq = 0;
    level::id_counters ids;
    std::optional<std::string> level_file;  // relative to the levels folder
  };
  result<rebuilt> rebuild_session(level::stored_session stored, token_pair tokens);
  // Fleet mode: the session as Redis holds it, joined to the fleet; made
  // there from `level` when Redis has none (none: not found).
  result<std::shared_ptr<level_session>> fleet_session(const std::string& name,
                                                       const std::optional<level::level_location>& level,
                                                       token_pair tokens, error_kind& code);
  std::shared_ptr<level_session> open_shared_session(const std::string& name);
  // Where sessions run: in fleet mode fleet_ioc_, else ioc_.
  boost::asio::io_context& session_context() { return fleet_ ? fleet_ioc_ : ioc_; }
  void start_fleet_threads();
  void stop_fleet_threads();
  result<std::shared_ptr<level_session>> fleet_new_session(const std::string& name,
                                                           const level::level_location& where, bool named,
                                                           error_kind& code);
  result<bool> fleet_options();
  result<bool> wait_for_redis(const fleet_settings& f);
  void recover_sessions();

  server_options options_;
  std::optional<fleet_settings> fleet_;  // fleet mode
  server_state state_;                   // what the sessions share
  net_state net_;  // what the connections share besides; refers to state_, so comes after it
  std::unique_ptr<level::asset_store> assets_;
  std::unique_ptr<thumbnails> thumbnails_;  // after assets_: it renders from the store
  boost::asio::io_context ioc_;
  boost::asio::executor_work_guard<boost::asio::io_context::executor_type> work_;
  boost::asio::signal_set signals_;
  boost::asio::steady_timer stop_timer_;
  std::shared_ptr<listener> listener_;
  std::shared_ptr<tls_files> tls_;
  std::vector<std::thread> threads_;
  // Fleet mode: the sessions' strands and every call that waits on Redis
  // (opening a session, listing the fleet's) run here, on threads of their
  // own, so that a slow Redis never holds an I/O thread.
  boost::asio::io_context fleet_ioc_;
  std::optional<boost::asio::executor_work_guard<boost::asio::io_context::executor_type>> fleet_work_;
  std::vector<std::thread> fleet_threads_;
  std::atomic<bool> stopping_{false};
  std::chrono::steady_clock::time_point stop_deadline_{};
  std::uint16_t port_ = 0;
  std::shared_ptr<level_session> first_session_;
  std::mutex create_mutex_;
};

}  // namespace roomcast::server
