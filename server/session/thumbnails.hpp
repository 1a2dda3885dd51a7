#pragma once

#include <condition_variable>
#include <cstdint>
#include <deque>
#include <filesystem>
#include <functional>
#include <map>
#include <memory>
#include <mutex>
#include <optional>
#include <string>
#include <thread>
#include <vector>

#include "level/asset_store.hpp"
#include "level/asset_thumbnail.hpp"

namespace roomcast::server {

// The asset browser's thumbnails (docs/http-api.md "GET
// /api/assets/thumbnail"): each made once per file on a thread of its own,
// off the I/O threads and one at a time, and kept as a PNG until the file's
// identity (size and modification time) changes or forget_all is called (an
// upload was replaced or deleted: an image or buffer may change a model that
// names it). Requests for a file being made wait for that one render.
class thumbnails {
 public:
  struct made {
    std::shared_ptr<const std::vector<std::uint8_t>> png;  // null on failure
    std::optional<std::uint64_t> triangles;
    std::string etag;    // "<bytes>-<mtime ns>" of the file it was made from
    std::string error;   // why not: the file does not load, or the queue is full
    std::string timing;  // how long making it took, as a Server-Timing header: load, draw, png
    bool busy = false;   // refused because max_queued files wait already
  };
  using callback = std::function<void(made)>;

  static constexpr std::size_t max_queued = 64;  // files waiting for their render
  static constexpr std::size_t max_kept = 4096;  // thumbnails kept; beyond, the oldest go

  explicit thumbnails(level::asset_store& assets);
  ~thumbnails();
  thumbnails(const thumbnails&) = delete;
  thumbnails& operator=(const thumbnails&) = delete;

  // `file` is resolved under the store's root. `done` runs on the render
  // thread, or at once on the caller's for a kept thumbnail or a refusal.
  void get(const std::filesystem::path& file, callback done);
  void forget_all();
  void stop();

  // A model's triangle count, when its thumbnail was made from the file as it is now.
  std::optional<std::uint64_t> triangles_of(const std::filesystem::path& file) const;

  // How many renders were made (for tests: a kept thumbnail makes none).
  std::uint64_t renders() const;

 private:
  struct kept {
    level::file_identity identity;
    made result;
    std::uint64_t order = 0;
  };
  void run();
  made render(const std::filesystem::path& file, const level::file_identity& id);
  void keep(const std::filesystem::path& file, const level::file_identity& id, const made& m);

  level::asset_store& assets_;
  mutable std::mutex mutex_;
  std::condition_variable wake_;
  std::deque<std::filesystem::path> queue_;
  std::map<std::filesystem::path, std::vector<callback>> waiting_;
  std::map<std::filesystem::path, kept> kept_;
  std::uint64_t next_order_ = 0;
  std::uint64_t renders_ = 0;
  std::uint64_t generation_ = 0;  // forget_all's count: a render begun before one is not kept
  bool stopping_ = false;
  std::thread thread_;
};

}  // namespace roomcast::server
