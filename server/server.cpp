#include "server/server.hpp"

#include <algorithm>
#include <cctype>

#include <spdlog/spdlog.h>
#include <boost/asio/post.hpp>

#include "server/listener.hpp"
#include "server/scene_builder.hpp"

namespace roomcast::server {
namespace {

namespace asio = boost::asio;
namespace fs = std::filesystem;

// How long stop() waits for clients to finish their close handshakes.
constexpr auto stop_grace = std::chrono::seconds(2);

int cores() {
  return std::max(1, int(std::thread::hardware_concurrency()));
}

std::string url_encode(std::string_view s) {
  static constexpr char hex[] = "0123456789ABCDEF";
  std::string out;
  for (unsigned char c : s) {
    if (std::isalnum(c) || c == '-' || c == '_' || c == '.' || c == '~') {
      out.push_back(char(c));
    } else {
      out.push_back('%');
      out.push_back(hex[c >> 4]);
      out.push_back(hex[c & 15]);
    }
  }
  return out;
}

render::result<std::shared_ptr<level_session>> load_session(asio::io_context& ioc, const server_options& o,
                                                            asset_store& assets, metrics& stats) {
  std::string name = o.level;
  const std::string ext = fs::path(name).extension().string();
  if (ext != ".json" && ext != ".obj") name += ".json";
  auto file = resolve_under_root(assets.root(), assets.root(), name);
  if (!file) return render::error{"--level: " + file.message()};
  auto opened = open_level(*file, assets);
  if (!opened) return opened.err();
  auto built = build_scene(opened->level, opened->level_dir, assets);
  if (!built) return render::error{file->filename().string() + ": " + built.message()};
  for (const std::string& w : opened->warnings) spdlog::warn("{}", w);
  for (const std::string& w : built->warnings) spdlog::warn("{}", w);
  spdlog::info("level {}: {} models, {} sprites, {} lights", opened->level.name, opened->level.models.size(),
               opened->level.sprites.size(), opened->level.lights.size());
  return std::make_shared<level_session>(ioc, o.session, std::move(opened->level), std::move(built->scene),
                                         stats, assets, opened->level_dir,
                                         ext == ".obj" ? std::nullopt : std::optional<fs::path>(*file));
}

}  // namespace

server::server(server_options options)
    : options_(std::move(options)),
      state_(options_.editor_token),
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
  state_.sessions.clear();
}

render::result<bool> server::start() {
  if (options_.session.empty() || options_.session.size() > max_id_bytes)
    return render::error{"--session: must be 1.." + std::to_string(max_id_bytes) + " bytes"};
  if (options_.editor_token.size() > max_token_bytes)
    return render::error{"--token: at most " + std::to_string(max_token_bytes) + " bytes"};
  std::error_code fec;
  if (!fs::is_directory(options_.levels_dir, fec))
    return render::error{"--levels: " + options_.levels_dir.string() + " is not a folder"};
  assets_ = std::make_unique<asset_store>(options_.levels_dir);
  state_.levels_root = assets_->root();
  auto session = load_session(ioc_, options_, *assets_, state_.stats);
  if (!session) return session.err();
  state_.sessions.emplace(options_.session, *session);

  if (fs::is_directory(options_.web_dir, fec))
    state_.web_root = fs::canonical(options_.web_dir, fec);
  else
    spdlog::warn("--web: {} is not a folder; no page is served", options_.web_dir.string());
  state_.default_view = options_.default_view;

  const int render_threads = options_.render_threads > 0 ? options_.render_threads : cores();
  // Two frames at once keep the cores busy while one is being encoded; each
  // frame's tiles may use every render thread.
  const int workers = std::min(2, render_threads);
  state_.renderer = std::make_unique<render_pool>(workers, render_threads, state_.stats);

  boost::system::error_code ec;
  const auto address = asio::ip::make_address(options_.host, ec);
  if (ec) return render::error{"--host: " + options_.host + ": " + ec.message()};
  listener_ = std::make_shared<listener>(ioc_, state_);
  ec = listener_->open({address, options_.port});
  if (ec)
    return render::error{"cannot listen on " + options_.host + ":" + std::to_string(options_.port) + ": " +
                         ec.message()};
  port_ = listener_->local_endpoint().port();
  listener_->run();
  (*session)->start();

  if (options_.handle_signals) {
    signals_.add(SIGINT);
    signals_.add(SIGTERM);
    signals_.async_wait([this](boost::system::error_code e, int sig) {
      if (e) return;
      spdlog::info("signal {}: stopping", sig);
      stop();
    });
  }
  const int io_threads = options_.io_threads > 0 ? options_.io_threads : std::clamp(cores() / 2, 2, 4);
  for (int i = 0; i < io_threads; ++i) threads_.emplace_back([this] { ioc_.run(); });
  spdlog::info("listening on {}:{} ({} I/O threads, {} render workers x {} threads)", options_.host, port_,
               io_threads, workers, render_threads);
  return true;
}

void server::stop() {
  if (stopping_.exchange(true)) return;
  asio::post(ioc_, [this] {
    boost::system::error_code ec;
    signals_.cancel(ec);
    if (listener_) listener_->stop();
    for (auto& [name, session] : state_.sessions) session->stop();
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
  if (state_.renderer) state_.renderer->stop();
}

std::string server::base_url() const {
  return "http://" + options_.host + ":" + std::to_string(port_);
}

std::string server::link(const std::string& token) const {
  return base_url() + "/?session=" + url_encode(options_.session) + "&token=" + url_encode(token);
}

}  // namespace roomcast::server
