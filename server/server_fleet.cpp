// Fleet mode's part of the server (docs/scale-out.md): sessions made in,
// or read from, the fleet's shared state in Redis, and the --redis option.
#include "server/server.hpp"

#include <chrono>
#include <thread>

#include <spdlog/spdlog.h>

#include "level/names.hpp"
#include "level/session_store.hpp"

namespace roomcast::server {

// Fleet mode: Redis has the session (a replica or the owner builds it from
// there), or it is made there from `level` at op 0.
result<std::shared_ptr<level_session>> server::fleet_session(
    const std::string& name, const std::optional<level::level_location>& level, token_pair tokens,
    error_kind& code) {
  code = error_kind::unavailable;
  fleet::redis_connection redis(fleet_->redis, fleet_->timeout);
  fleet::session_log log(redis, name);
  for (int attempt = 0; attempt < 2; ++attempt) {
    auto stored = log.load();
    if (!stored) return error{"the fleet's shared state: " + stored.message()};
    if (*stored) {
      const std::int64_t clock_ms = (*stored)->clock_ms;
      level::stored_session& st = (*stored)->session;
      token_pair kept(st.editor_token, st.viewer_token);
      auto built = rebuild_session(std::move(st), std::move(kept));
      if (!built) {
        code = error_kind::invalid_argument;
        return built.err();
      }
      built->session->join_fleet(*fleet_, built->op_seq, clock_ms);
      spdlog::info("session {} from the fleet at op {}", name, built->op_seq);
      return built->session;
    }
    if (!level) {
      code = error_kind::not_found;
      return error{"no session \"" + name + "\" in the fleet"};
    }
    auto s = load_session(name, *level, tokens, code);
    if (!s) return s;
    std::optional<std::string> relative;
    if (!level->bare_obj) relative = level->file.lexically_relative(assets_->root()).generic_string();
    const std::int64_t now_ms = std::chrono::duration_cast<std::chrono::milliseconds>(
                                    std::chrono::system_clock::now().time_since_epoch())
                                    .count();
    auto made = log.create((*s)->tokens().editor(), (*s)->tokens().viewer(),
                           level::snapshot_text(0, relative, (*s)->initial_level()), now_ms);
    if (!made) return error{"the fleet's shared state: " + made.message()};
    if (*made) {
      (*s)->join_fleet(*fleet_, 0, now_ms);
      return s;
    }
    // Another node made it meanwhile: take theirs.
  }
  return error{"session \"" + name + "\" could not be made in the fleet"};
}

// POST /api/sessions in fleet mode: a name no node of the fleet has.
result<std::shared_ptr<level_session>> server::fleet_new_session(const std::string& name,
                                                                 const level::level_location& where,
                                                                 bool named, error_kind& code) {
  fleet::redis_connection redis(fleet_->redis, fleet_->timeout);
  auto taken = fleet::session_log(redis, name).load();
  if (!taken) {
    code = error_kind::unavailable;
    return error{"the fleet's shared state: " + taken.message()};
  }
  if (*taken) {
    code = error_kind::conflict;
    return error{"\"" + name + "\" exists in the fleet" + (named ? "" : "; name the session")};
  }
  return fleet_session(name, where, token_pair{}, code);
}

// Redis answers PING within --redis-wait: a node started before its Redis
// (a container fleet, a reboot) waits rather than exits at the first try.
result<bool> server::wait_for_redis(const fleet_settings& f) {
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(options_.redis_wait_seconds);
  for (bool told = false;; told = true) {
    fleet::redis_connection probe(f.redis, f.timeout);
    auto pong = probe.command({"PING"});
    if (pong && !pong->is_error()) return true;
    const std::string why = pong ? pong->text : pong.message();
    if (std::chrono::steady_clock::now() >= deadline || stopping_)
      return error{"--redis " + options_.redis + ": " + why + " (waited " +
                   std::to_string(options_.redis_wait_seconds) + " s, --redis-wait)"};
    if (!told)
      spdlog::warn("--redis {}: {}; trying again for up to {} s", options_.redis, why,
                   options_.redis_wait_seconds);
    std::this_thread::sleep_for(std::chrono::milliseconds(500));
  }
}

namespace {

// Threads that may wait on Redis: each session's strand waits for its
// appends there, and several sessions (and openings, and listings) may wait
// at once.
constexpr int fleet_thread_count = 4;

}  // namespace

void server::start_fleet_threads() {
  fleet_work_.emplace(fleet_ioc_.get_executor());
  for (int i = 0; i < fleet_thread_count; ++i) fleet_threads_.emplace_back([this] { fleet_ioc_.run(); });
}

// After the I/O threads have ended: the sessions' last steps (each one's
// snapshot to Redis) run out, for at most a few seconds more.
void server::stop_fleet_threads() {
  if (!fleet_work_) return;
  fleet_work_.reset();
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(5);
  while (!fleet_ioc_.stopped() && std::chrono::steady_clock::now() < deadline)
    std::this_thread::sleep_for(std::chrono::milliseconds(10));
  fleet_ioc_.stop();
  for (auto& t : fleet_threads_)
    if (t.joinable()) t.join();
  fleet_threads_.clear();
}

// --redis and --node-id: fleet mode's settings.
result<bool> server::fleet_options() {
  if (options_.redis.empty()) return true;
  auto address = fleet::parse_redis_url(options_.redis);
  if (!address) return address.err();
  fleet_settings f;
  f.redis = *address;
  f.node = state_.node_id;
  if (auto up = wait_for_redis(f); !up) return up.err();
  spdlog::info("fleet mode: node {}, shared state in {}", f.node, f.redis.url());
  fleet_ = f;
  return true;
}

// A session another node made (fleet mode), the first time a client of it
// comes here; none when the fleet has no such session.
std::shared_ptr<level_session> server::open_shared_session(const std::string& name) {
  if (!fleet_ || !level::is_session_name(name)) return nullptr;
  std::lock_guard lock(create_mutex_);
  if (auto s = state_.find_session(name)) return s;
  if (stopping_) return nullptr;
  error_kind code{};
  auto s = fleet_session(name, std::nullopt, token_pair{}, code);
  if (!s) {
    if (code != error_kind::not_found) spdlog::warn("session {}: {}", name, s.message());
    return nullptr;
  }
  (*s)->set_max_participants(options_.max_clients_per_session);
  state_.add_session(*s);
  (*s)->start();
  return *s;
}

}  // namespace roomcast::server
