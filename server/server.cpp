#include "server/server.hpp"

#include <algorithm>
#include <cctype>

#include <netdb.h>
#include <unistd.h>

#include <spdlog/spdlog.h>
#include <boost/asio/post.hpp>

#include "level/level_files.hpp"
#include "level/names.hpp"
#include "level/session_level.hpp"
#include "level/session_store.hpp"
#include "server/net/forwarded.hpp"
#include "server/net/listener.hpp"
#include "server/net/tls_context.hpp"

namespace roomcast::server {
namespace {

namespace asio = boost::asio;
namespace fs = std::filesystem;

// How long stop() waits for clients to finish their close handshakes.
constexpr auto stop_grace = std::chrono::seconds(2);

int cores() {
  return std::max(1, int(std::thread::hardware_concurrency()));
}

// A session's folder, written afresh: a snapshot at op_seq (an empty
// journal) and its tokens. New sessions start at op 0; a recovered one at the op
// its replay reached.
level_session::persistence open_store(const server_options& o, const level_session& session,
                                      std::uint64_t op_seq, const level::level_doc& level,
                                      const std::optional<std::string>& level_file) {
  level_session::persistence p;
  p.snapshot_every = o.snapshot_every;
  p.op_seq = op_seq;
  auto store = level::session_store::open(o.state_dir / session.name());
  if (!store) {
    p.failure = store.message();
    return p;
  }
  // The snapshot first: a folder is a session once its session.json is
  // there, so a power cut between the two leaves no session without a level.
  if (auto s = (*store)->write_snapshot(op_seq, level_file, level); !s)
    p.failure = s.message();
  else if (auto w =
               (*store)->write_meta(session.name(), session.tokens().editor(), session.tokens().viewer());
           !w)
    p.failure = w.message();
  else
    p.store = std::move(*store);
  return p;
}

// A node id: 1..64 of A-Z a-z 0-9 . _ - (a host name passes), safe in a
// metric label, a log line and a Redis key.
std::optional<std::string> check_node_id(const std::string& id) {
  const auto allowed = [](char c) {
    return std::isalnum(static_cast<unsigned char>(c)) || c == '.' || c == '_' || c == '-';
  };
  if (id.empty() || id.size() > 64 || !std::all_of(id.begin(), id.end(), allowed))
    return "\"" + id + "\" is not a node id: 1..64 of A-Z a-z 0-9 . _ -";
  return std::nullopt;
}

// --node-id, or the machine's host name: in a fleet each machine (or
// Kubernetes pod) then has a distinct, stable name without the option.
std::string node_id_of(const server_options& o) {
  if (!o.node_id.empty()) return o.node_id;
  char name[256] = {};
  if (::gethostname(name, sizeof name - 1) == 0 && !check_node_id(name)) return name;
  return "localhost";
}

// GET /api/sessions in fleet mode: every session's name, tokens and owner.
result<std::vector<net_state::shared_session>> list_fleet_sessions(const fleet_settings& f) {
  fleet::redis_connection redis(f.redis, f.timeout);
  auto names = fleet::list_sessions(redis);
  if (!names) return names.err();
  std::vector<net_state::shared_session> out;
  for (const std::string& name : *names) {
    const fleet::session_keys keys(name);
    auto meta = redis.command({"HMGET", keys.meta, "editor_token", "viewer_token"});
    auto lease = redis.command({"GET", keys.lease});
    if (!meta || !lease)
      return error{"the fleet's shared state: " + (meta ? lease.message() : meta.message())};
    if (meta->items.size() != 2 || meta->items[0].is_nil()) continue;  // being made
    std::string owner = lease->is_nil() ? std::string() : lease->text.substr(0, lease->text.rfind('/'));
    out.push_back({name, meta->items[0].text, meta->items[1].text, std::move(owner)});
  }
  return out;
}

}  // namespace

// A session on a level file (or a bare OBJ) found under the levels folder,
// with a new folder in the state folder when there is one.
// On failure `code` says which kind: too_large for a level over
// --max-level-triangles, asset_error for an asset it names that does not
// load, invalid_argument for the rest.
result<std::shared_ptr<level_session>> server::load_session(const std::string& session,
                                                            const level::level_location& where,
                                                            token_pair tokens, error_kind& code) {
  code = error_kind::invalid_argument;
  level::asset_store& assets = *assets_;
  auto opened = level::open_session_level(where.file, assets, options_.max_level_triangles);
  if (auto* f = std::get_if<level::open_failure>(&opened)) {
    if (f->code == level::open_error::too_large) code = error_kind::too_large;
    if (f->code == level::open_error::asset_error) code = error_kind::asset_error;
    return error{f->message};
  }
  auto& next = std::get<level::session_level>(opened);
  spdlog::info("level {}: {} models, {} sprites, {} lights", next.level.name, next.level.models.size(),
               next.level.sprites.size(), next.level.lights.size());
  std::optional<fs::path> level_file;
  std::optional<std::string> relative;
  if (!where.bare_obj) {
    level_file = where.file;
    relative = where.file.lexically_relative(assets.root()).generic_string();
  }
  const level::level_doc first = next.level;
  auto s = std::make_shared<level_session>(session_context(), session, std::move(next), state_.stats, assets,
                                           level_file, std::move(tokens));
  s->set_max_level_triangles(options_.max_level_triangles);
  s->set_lock_idle(options_.lock_idle);
  s->set_link_base(options_.public_url);
  s->set_node(state_.node_id);
  if (!options_.state_dir.empty() && !fleet_) s->persist_to(open_store(options_, *s, 0, first, relative));
  return s;
}

// Options a program set out of range (the command line checks its own).
std::optional<std::string> check_limits(const server_options& o) {
  if (o.max_message_bytes < 1024 || o.max_message_bytes > (16u << 20))
    return "--max-message-bytes: must be in 1024..16777216";
  if (o.max_view_width < min_view_width || o.max_view_width > max_view_width)
    return "--max-view-width: must be in " + std::to_string(min_view_width) + ".." +
           std::to_string(max_view_width);
  if (o.max_view_height < min_view_height || o.max_view_height > max_view_height)
    return "--max-view-height: must be in " + std::to_string(min_view_height) + ".." +
           std::to_string(max_view_height);
  if (o.max_unacked_frames < 1 || o.max_unacked_frames > 64) return "--max-unacked-frames: must be in 1..64";
  if (o.max_send_window < 1 || o.max_send_window > 64) return "--max-send-window: must be in 1..64";
  if (o.max_upload_bytes < 1) return "--max-upload-bytes: must be at least 1";
  if (o.max_asset_triangles < 1) return "--max-asset-triangles: must be at least 1";
  if (o.max_level_triangles < 1) return "--max-level-triangles: must be at least 1";
  return std::nullopt;
}

namespace {

// What a recovered session's level file holds, with paths as the session
// holds them; an empty level when there is none (a bare OBJ's level, a file
// gone), which any level with something in it differs from.
level::level_doc saved_level_of(const std::optional<fs::path>& file, const fs::path& root) {
  if (!file) return {};
  auto parsed = level::read_level_file(*file, root);
  if (!parsed) return {};
  level::rebase_asset_paths(parsed->level, file->parent_path(), root);
  return std::move(parsed->level);
}

}  // namespace

// A session from its folder in the state folder: the snapshot, the journal
// replayed onto it, then a new snapshot of the result (an empty journal).
result<std::shared_ptr<level_session>> server::recover_session(const fs::path& dir) {
  auto stored = level::read_session_folder(dir);
  if (!stored) return stored.err();
  if (stored->name != dir.filename().string())
    return error{"session.json names session \"" + stored->name + "\""};
  const std::string name = stored->name;
  const std::uint64_t snapshot_seq = stored->op_seq;
  token_pair tokens(stored->editor_token, stored->viewer_token);
  if (name == options_.session && !options_.editor_token.empty())
    tokens = token_pair(options_.editor_token, stored->viewer_token);
  const std::size_t records = stored->records.size();
  // The history starts from the snapshot, with the journal's ops after it.
  level::level_doc history_base = stored->level;
  std::vector<level::journal_record> history_records = stored->records;
  auto built = rebuild_session(std::move(*stored), std::move(tokens));
  if (!built) return built.err();
  level_session::persistence p = open_store(options_, *built->session, built->op_seq,
                                            built->session->initial_level(), built->level_file);
  p.ids = built->ids;
  p.history_base = std::move(history_base);
  p.history_records = std::move(history_records);
  built->session->persist_to(std::move(p));
  spdlog::info("session {} recovered at op {} ({} ops from the journal onto the snapshot at op {})", name,
               built->op_seq, records, snapshot_seq);
  return built->session;
}

result<server::rebuilt> server::rebuild_session(level::stored_session stored, token_pair tokens) {
  const std::string name = stored.name;
  const fs::path& root = assets_->root();
  level::id_counters ids;
  level::replayed_session r = level::replay(std::move(stored), ids, {*assets_, root});
  for (const std::string& w : r.warnings) spdlog::warn("session {}: {}", name, w);
  std::optional<fs::path> level_file;
  if (r.level_file) {
    auto f = level::resolve_under_root(root, root, *r.level_file);
    if (f)
      level_file = *f;
    else
      spdlog::warn("session {}: level file {}", name, f.message());
  }
  // A recovered level over a lowered limit still opens (it is the users'
  // work); edits that add to it are refused.
  auto opened = level::open_session_level(r.level, "the level", *assets_, std::nullopt);
  if (auto* f = std::get_if<level::open_failure>(&opened)) return error{f->message};
  auto s = std::make_shared<level_session>(session_context(), name,
                                           std::move(std::get<level::session_level>(opened)), state_.stats,
                                           *assets_, level_file, std::move(tokens));
  s->set_max_level_triangles(options_.max_level_triangles);
  s->set_lock_idle(options_.lock_idle);
  s->set_link_base(options_.public_url);
  s->set_node(state_.node_id);
  s->set_saved_level(saved_level_of(level_file, root));
  return rebuilt{s, r.op_seq, ids, r.level_file};
}

// Every session the state folder holds. One that cannot be read is moved
// aside (kept for a person to look at) and the server goes on without it.
void server::recover_sessions() {
  std::error_code ec;
  fs::create_directories(options_.state_dir, ec);
  if (ec) {
    spdlog::error("--state-dir {}: {}; sessions cannot be kept", options_.state_dir.string(), ec.message());
    return;
  }
  std::vector<fs::path> dirs;
  for (const auto& entry : fs::directory_iterator(options_.state_dir, ec))
    if (entry.is_directory(ec) && level::is_session_name(entry.path().filename().string()) &&
        fs::exists(entry.path() / "session.json", ec))
      dirs.push_back(entry.path());
  std::sort(dirs.begin(), dirs.end());
  for (const fs::path& dir : dirs) {
    auto s = recover_session(dir);
    if (s) {
      (*s)->set_max_participants(options_.max_clients_per_session);
      state_.add_session(*s);
      continue;
    }
    fs::path aside = dir;
    aside += ".unrecovered";
    for (int n = 2; fs::exists(aside, ec); ++n) {
      aside = dir;
      aside += ".unrecovered-" + std::to_string(n);
    }
    fs::rename(dir, aside, ec);
    spdlog::error("session {} cannot be recovered: {}; its folder is kept as {}", dir.filename().string(),
                  s.message(), aside.filename().string());
  }
}

server::server(server_options options)
    : options_(std::move(options)),
      net_(state_, options_.admin_token),
      work_(ioc_.get_executor()),
      signals_(ioc_),
      stop_timer_(ioc_) {}

server::~server() {
  stop();
  wait();
  // The sessions' timers belong to ioc_, which goes first (it is declared
  // later): drop them now. Connections still in ioc_'s queues release their
  // own references when it is destroyed, while state_ is still alive.
  listener_.reset();
  state_.clear_sessions();
}

result<bool> server::check_options() const {
  if (auto bad = level::check_session_name(options_.session)) return error{"--session: " + *bad};
  if (options_.editor_token.size() > max_token_bytes)
    return error{"--token: at most " + std::to_string(max_token_bytes) + " bytes"};
  if (options_.admin_token.size() > max_token_bytes)
    return error{"--admin-token: at most " + std::to_string(max_token_bytes) + " bytes"};
  if (auto bad = check_limits(options_)) return error{*bad};
  if (!options_.node_id.empty())
    if (auto bad = check_node_id(options_.node_id)) return error{"--node-id: " + *bad};
  std::error_code fec;
  if (!fs::is_directory(options_.levels_dir, fec))
    return error{"--levels: " + options_.levels_dir.string() + " is not a folder"};
  return true;
}

result<bool> server::check_net_options() {
  if (!options_.public_url.empty()) {
    auto url = normalize_public_url(options_.public_url);
    if (!url) return url.err();
    options_.public_url = *url;
  }
  for (std::string& proxy : options_.trusted_proxies) {
    boost::system::error_code ec;
    const auto address = asio::ip::make_address(proxy, ec);
    if (ec) return error{"--trusted-proxy " + proxy + ": not an IP address: " + ec.message()};
    proxy = address.to_string();  // the form the peer's address is compared in
  }
  if (options_.tls_cert.empty() != options_.tls_key.empty())
    return error{options_.tls_cert.empty() ? "--tls-key needs --tls-cert" : "--tls-cert needs --tls-key"};
  if (!options_.tls_cert.empty()) {
    auto tls = tls_files::load(options_.tls_cert, options_.tls_key);
    if (!tls) return tls.err();
    tls_ = *tls;
  }
  return true;
}

result<bool> server::open_first_session() {
  if (auto recovered = state_.find_session(options_.session)) {
    first_session_ = recovered;
    // The session's own level wins over --level: say so when they differ.
    if (const std::string level = recovered->info().level; fs::path(options_.level).stem().string() != level)
      spdlog::warn(
          "session {} goes on with its level {} from {}; --level {} is not loaded (load it from the "
          "page, or name another --session)",
          options_.session, level, options_.state_dir.string(), options_.level);
    return true;
  }
  auto found = level::find_level(assets_->root(), options_.level);
  if (auto* f = std::get_if<level::open_failure>(&found)) return error{"--level: " + f->message};
  error_kind code{};
  if (fleet_) {
    auto session = fleet_session(options_.session, std::get<level::level_location>(found),
                                 token_pair(options_.editor_token), code);
    if (!session) return error{"--session " + options_.session + ": " + session.message()};
    (*session)->set_max_participants(options_.max_clients_per_session);
    first_session_ = *session;
    state_.add_session(*session);
    return true;
  }
  auto session = load_session(options_.session, std::get<level::level_location>(found),
                              token_pair(options_.editor_token), code);
  if (!session) return error{"--level: " + session.message()};
  (*session)->set_max_participants(options_.max_clients_per_session);
  first_session_ = *session;
  state_.add_session(*session);
  return true;
}

void server::share_settings() {
  // What the sessions read: the limits on each client.
  state_.default_view = options_.default_view;
  state_.messages_per_second = options_.messages_per_second;
  state_.max_view_width = options_.max_view_width;
  state_.max_view_height = options_.max_view_height;
  state_.max_unacked_frames = options_.max_unacked_frames;
  state_.video = options_.video;
  state_.max_send_window = options_.max_send_window;
  state_.half_size_under_load = options_.half_size_under_load;
  // Clients that ask for no size get the default view, which must fit too.
  state_.default_view.width = std::min(state_.default_view.width, options_.max_view_width);
  state_.default_view.height = std::min(state_.default_view.height, options_.max_view_height);
  // What the network reads: the page, the origins and addresses, the sizes it accepts.
  std::error_code fec;
  if (fs::is_directory(options_.web_dir, fec))
    net_.web_root = fs::canonical(options_.web_dir, fec);
  else
    spdlog::warn("--web: {} is not a folder; no page is served", options_.web_dir.string());
  net_.allowed_origins = options_.allowed_origins;
  // Pages served under the public URL open sessions with it as their Origin.
  if (!options_.public_url.empty()) net_.allowed_origins.push_back(options_.public_url);
  net_.public_url = options_.public_url;
  net_.trusted_proxies = options_.trusted_proxies;
  net_.max_message_bytes = options_.max_message_bytes;
  net_.max_upload_bytes = options_.max_upload_bytes;
}

result<bool> server::listen() {
  boost::system::error_code ec;
  const auto address = asio::ip::make_address(options_.host, ec);
  if (ec) return error{"--host: " + options_.host + ": " + ec.message()};
  listener_ = std::make_shared<listener>(ioc_, net_, tls_);
  ec = listener_->open({address, options_.port});
  if (ec)
    return error{"cannot listen on " + options_.host + ":" + std::to_string(options_.port) + ": " +
                 ec.message()};
  port_ = listener_->local_endpoint().port();
  listener_->run();
  return true;
}

result<bool> server::start() {
  if (auto checked = check_options(); !checked) return checked;
  if (auto checked = check_net_options(); !checked) return checked;
  render::obj_limits obj_limits;
  obj_limits.max_triangles = options_.max_asset_triangles;
  obj_limits.max_triangles_name = "the server's --max-asset-triangles";
  assets_ = std::make_unique<level::asset_store>(options_.levels_dir, obj_limits);
  net_.levels_root = assets_->root();
  net_.obj_limits = obj_limits;
  state_.node_id = node_id_of(options_);
  state_.stats.node = state_.node_id;
  if (auto fleet = fleet_options(); !fleet) return fleet.err();
  if (fleet_) start_fleet_threads();
  // In fleet mode every session's state is in Redis, not in the state folder.
  if (!options_.state_dir.empty() && !fleet_) recover_sessions();
  if (auto opened = open_first_session(); !opened) return opened;
  if (fleet_) {
    state_.open_shared_session = [this](const std::string& name,
                                        std::function<void(std::shared_ptr<level_session>)> done) {
      asio::post(fleet_ioc_, [this, name, done = std::move(done)] { done(open_shared_session(name)); });
    };
    net_.fleet_sessions = [f = *fleet_] { return list_fleet_sessions(f); };
    net_.off_io = [this](std::function<void()> work) { asio::post(fleet_ioc_, std::move(work)); };
  }
  net_.create_session = [this](std::string level, std::optional<std::string> name) {
    return create_session(std::move(level), std::move(name));
  };
  // Every session, not only those naming the file: an image or MTL is used through the models.
  thumbnails_ = std::make_unique<thumbnails>(*assets_);
  net_.thumbs = thumbnails_.get();
  net_.asset_changed = [this](const fs::path& file) {
    assets_->forget(file);
    thumbnails_->forget_all();
    for (const auto& session : state_.sessions()) session->reload_assets();
  };
  share_settings();

  const int render_threads = options_.render_threads > 0 ? options_.render_threads : cores();
  // Two frames at once keep the cores busy while one is being encoded; each
  // frame's tiles may use every render thread.
  const int workers = std::min(2, render_threads);
  state_.renderer = std::make_unique<render_pool>(workers, render_threads, state_.stats);
  if (auto listening = listen(); !listening) return listening;
  for (const auto& session : state_.sessions()) session->start();

  if (options_.handle_signals) {
    signals_.add(SIGINT);
    signals_.add(SIGTERM);
    if (tls_) signals_.add(SIGHUP);
    wait_for_signal();
  }
  const int io_threads = options_.io_threads > 0 ? options_.io_threads : std::clamp(cores() / 2, 2, 4);
  for (int i = 0; i < io_threads; ++i) threads_.emplace_back([this] { ioc_.run(); });
  spdlog::info("listening on {}:{} ({}, {} I/O threads, {} render workers x {} threads)", options_.host,
               port_, tls_ ? "HTTPS and WSS" : "plain HTTP", io_threads, workers, render_threads);
  return true;
}

// SIGINT and SIGTERM stop the server; SIGHUP reads the TLS files again (a
// renewed certificate), for new connections only: open ones go on.
void server::wait_for_signal() {
  signals_.async_wait([this](boost::system::error_code e, int sig) {
    if (e) return;
    if (sig != SIGHUP) {
      spdlog::info("signal {}: stopping", sig);
      return stop();
    }
    if (auto reloaded = tls_->reload(); reloaded)
      spdlog::info("SIGHUP: the TLS certificate and key are read again; new connections use them");
    else
      spdlog::error("SIGHUP: {}; connections go on with the certificate loaded before", reloaded.message());
    wait_for_signal();
  });
}

void server::stop() {
  if (stopping_.exchange(true)) return;
  asio::post(ioc_, [this] {
    boost::system::error_code ec;
    signals_.cancel(ec);
    if (listener_) listener_->stop();
    for (const auto& session : state_.sessions()) session->stop();
    work_.reset();
    stop_deadline_ = std::chrono::steady_clock::now() + stop_grace;
    poll_stopped();
  });
}

// Waits (without blocking a thread) until every client has closed, or the
// grace period is over; then ends the I/O threads.
void server::poll_stopped() {
  if (state_.stats.clients.load() == 0 || std::chrono::steady_clock::now() >= stop_deadline_) {
    ioc_.stop();
    return;
  }
  stop_timer_.expires_after(std::chrono::milliseconds(20));
  stop_timer_.async_wait([this](boost::system::error_code) { poll_stopped(); });
}

void server::wait() {
  for (auto& t : threads_)
    if (t.joinable()) t.join();
  threads_.clear();
  stop_fleet_threads();
  if (state_.renderer) state_.renderer->stop();
  if (thumbnails_) thumbnails_->stop();
}

std::string server::listen_url() const {
  const bool v6 = options_.host.find(':') != std::string::npos;
  const std::string host = v6 ? "[" + options_.host + "]" : options_.host;
  return std::string(tls_ ? "https" : "http") + "://" + host + ":" + std::to_string(port_);
}

std::string server::link_host() const {
  boost::system::error_code ec;
  const auto address = asio::ip::make_address(options_.host, ec);
  if (ec || !address.is_unspecified()) return address.is_v6() ? "[" + options_.host + "]" : options_.host;
  char name[256] = {};
  addrinfo* found = nullptr;
  if (::gethostname(name, sizeof name - 1) == 0 && name[0] &&
      ::getaddrinfo(name, nullptr, nullptr, &found) == 0) {
    ::freeaddrinfo(found);
    return name;
  }
  return "127.0.0.1";
}

std::string server::base_url() const {
  if (!options_.public_url.empty()) return options_.public_url;
  return std::string(tls_ ? "https" : "http") + "://" + link_host() + ":" + std::to_string(port_);
}

std::string server::link(const std::string& token) const {
  return base_url() + session_link(options_.session, token);
}

std::string server::editor_token() const {
  return first_session_ ? first_session_->tokens().editor() : std::string();
}

std::string server::viewer_token() const {
  return first_session_ ? first_session_->tokens().viewer() : std::string();
}

// POST /api/sessions: a new session on a level, started at once.
std::variant<std::shared_ptr<level_session>, session_refusal> server::create_session(
    std::string level, std::optional<std::string> name) {
  if (const auto bad = name ? level::check_session_name(*name) : std::nullopt)
    return session_refusal{400, error_kind::invalid_argument, "session: " + *bad};
  // The level is found by the rule of load_level and --level, so that all
  // three say the same.
  auto found = level::find_level(assets_->root(), level);
  if (auto* f = std::get_if<level::open_failure>(&found)) {
    if (f->code == level::open_error::not_found)
      return session_refusal{404, error_kind::not_found, "level: " + f->message};
    return session_refusal{400, error_kind::invalid_argument, "level: " + f->message};
  }
  const auto& where = std::get<level::level_location>(found);
  std::string base = name ? *name : where.file.stem().string();
  if (!level::is_session_name(base)) base = "session";
  // One at a time, so that two requests cannot both take a free name.
  std::lock_guard lock(create_mutex_);
  if (state_.sessions().size() >= options_.max_sessions)
    return session_refusal{409, error_kind::full,
                           "the server holds " + std::to_string(options_.max_sessions) +
                               " sessions, its limit (--max-sessions)"};
  std::string chosen = base;
  for (int n = 2; state_.find_session(chosen); ++n) {
    if (name) return session_refusal{409, error_kind::conflict, "session: \"" + *name + "\" exists"};
    const std::string suffix = "-" + std::to_string(n);
    chosen = base.substr(0, level::max_session_name_bytes - suffix.size()) + suffix;
  }
  error_kind code{};
  auto session = fleet_ ? fleet_new_session(chosen, where, name.has_value(), code)
                        : load_session(chosen, where, token_pair{}, code);
  if (!session) {
    const int status = code == error_kind::invalid_argument ? 400
                       : code == error_kind::conflict       ? 409
                       : code == error_kind::unavailable    ? 503
                                                            : 422;
    return session_refusal{status, code,
                           (code == error_kind::conflict ? "session: " : "level: ") + session.message()};
  }
  if (stopping_) return session_refusal{503, error_kind::internal, "the server is stopping"};
  (*session)->set_max_participants(options_.max_clients_per_session);
  state_.add_session(*session);
  (*session)->start();
  spdlog::info("session {} opened on level {}", chosen, level);
  return *session;
}

}  // namespace roomcast::server
