#include "server/session/thumbnails.hpp"

#include <chrono>
#include <cstdio>
#include <exception>

#include "codecs/image_encoders.hpp"

namespace roomcast::server {
namespace {

thumbnails::made failed(std::string why, bool busy = false) {
  thumbnails::made m;
  m.error = std::move(why);
  m.busy = busy;
  return m;
}

}  // namespace

thumbnails::thumbnails(level::asset_store& assets) : assets_(assets), thread_([this] { run(); }) {}

thumbnails::~thumbnails() {
  stop();
}

void thumbnails::stop() {
  {
    std::lock_guard lock(mutex_);
    if (stopping_) return;
    stopping_ = true;
  }
  wake_.notify_all();
  if (thread_.joinable()) thread_.join();
}

std::uint64_t thumbnails::renders() const {
  std::lock_guard lock(mutex_);
  return renders_;
}

std::optional<std::uint64_t> thumbnails::triangles_of(const std::filesystem::path& file) const {
  auto id = level::identity_of(file);
  std::lock_guard lock(mutex_);
  auto it = kept_.find(file);
  if (!id || it == kept_.end() || !(it->second.identity == *id)) return std::nullopt;
  return it->second.result.triangles;
}

void thumbnails::forget_all() {
  std::lock_guard lock(mutex_);
  kept_.clear();
  ++generation_;
}

void thumbnails::get(const std::filesystem::path& file, callback done) {
  auto id = level::identity_of(file);
  if (!id) return done(failed(assets_.relative(id.message())));
  std::unique_lock lock(mutex_);
  if (auto it = kept_.find(file); it != kept_.end() && it->second.identity == *id) {
    made m = it->second.result;
    lock.unlock();
    return done(std::move(m));
  }
  if (auto it = waiting_.find(file); it != waiting_.end()) {
    it->second.push_back(std::move(done));
    return;
  }
  if (queue_.size() >= max_queued || stopping_) {
    lock.unlock();
    return done(failed("the server is making other thumbnails; ask again shortly", true));
  }
  waiting_[file].push_back(std::move(done));
  queue_.push_back(file);
  lock.unlock();
  wake_.notify_one();
}

void thumbnails::run() {
  for (;;) {
    std::filesystem::path file;
    std::uint64_t generation = 0;
    {
      std::unique_lock lock(mutex_);
      wake_.wait(lock, [&] { return stopping_ || !queue_.empty(); });
      if (stopping_) break;
      file = std::move(queue_.front());
      queue_.pop_front();
      generation = generation_;
    }
    made m;
    auto id = level::identity_of(file);
    if (!id)
      m.error = assets_.relative(id.message());
    else
      m = render(file, *id);
    std::vector<callback> done;
    {
      std::lock_guard lock(mutex_);
      ++renders_;
      if (id && generation == generation_) keep(file, *id, m);
      done = std::move(waiting_[file]);
      waiting_.erase(file);
    }
    for (auto& d : done) d(m);
  }
  // Whoever still waits hears that no thumbnail is coming.
  std::map<std::filesystem::path, std::vector<callback>> left;
  {
    std::lock_guard lock(mutex_);
    left.swap(waiting_);
    queue_.clear();
  }
  for (auto& [file, done] : left)
    for (auto& d : done) d(failed("the server is stopping", true));
}

thumbnails::made thumbnails::render(const std::filesystem::path& file, const level::file_identity& id) {
  made m;
  m.etag = "\"" + std::to_string(id.bytes) + "-" + std::to_string(id.mtime_ns) + "\"";
  try {
    auto t = level::make_thumbnail(file, assets_);
    if (!t) {
      m.error = t.message();
      return m;
    }
    const auto t0 = std::chrono::steady_clock::now();
    auto png = render::encode_png(t->picture, 6);
    const double png_ms =
        std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
    char timing[96];
    std::snprintf(timing, sizeof timing, "load;dur=%.2f, draw;dur=%.2f, png;dur=%.2f", t->load_ms, t->draw_ms,
                  png_ms);
    m.timing = timing;
    if (!png) {
      m.error = png.message();
      return m;
    }
    m.png = std::make_shared<const std::vector<std::uint8_t>>(std::move(*png));
    m.triangles = t->triangles;
  } catch (const std::exception& e) {  // std::bad_alloc on a model too big to draw
    m.error = file.filename().string() + ": cannot draw a thumbnail: " + e.what();
  }
  return m;
}

// Failures are kept too: a broken file is not loaded again until it changes.
void thumbnails::keep(const std::filesystem::path& file, const level::file_identity& id, const made& m) {
  if (kept_.size() >= max_kept && !kept_.contains(file)) {
    auto oldest = kept_.begin();
    for (auto it = kept_.begin(); it != kept_.end(); ++it)
      if (it->second.order < oldest->second.order) oldest = it;
    kept_.erase(oldest);
  }
  kept_[file] = kept{id, m, next_order_++};
}

}  // namespace roomcast::server
