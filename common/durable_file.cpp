#include "common/durable_file.hpp"

#include <fcntl.h>
#include <unistd.h>

#include <cerrno>
#include <random>
#include <string_view>
#include <system_error>
#include <utility>

#include "common/file_trace.hpp"
#include "common/files.hpp"

namespace roomcast::common {
namespace {

namespace fs = std::filesystem;

class file_descriptor {
 public:
  explicit file_descriptor(int fd) : fd_(fd) {}
  ~file_descriptor() {
    if (fd_ >= 0) ::close(fd_);
  }
  file_descriptor(const file_descriptor&) = delete;
  file_descriptor& operator=(const file_descriptor&) = delete;
  int get() const { return fd_; }
  // Closes now, so a failed close (lost data on some file systems) is seen.
  bool close() {
    const int fd = std::exchange(fd_, -1);
    return ::close(fd) == 0;
  }

 private:
  int fd_;
};

}  // namespace

result<fs::path> write_temporary(const fs::path& dir, const std::string& stem, const std::string& bytes,
                                 unsigned mode) {
  static thread_local std::mt19937_64 rng{std::random_device{}()};
  fs::path tmp;
  int fd = -1;
  for (int attempt = 0; attempt < 100 && fd < 0; ++attempt) {
    tmp =
        dir / ("." + stem + ".tmp-" + std::to_string(::getpid()) + "-" + std::to_string(rng() % 1000000000));
    fd = traced_open(tmp.c_str(), O_WRONLY | O_CREAT | O_EXCL | O_CLOEXEC, mode);
    if (fd < 0 && errno != EEXIST) return error{"cannot create a temporary file: " + errno_text(errno)};
  }
  if (fd < 0) return error{"cannot create a temporary file"};
  file_descriptor file(fd);
  auto fail = [&](std::string_view what, int e) {
    std::error_code ignored;
    fs::remove(tmp, ignored);
    return error{std::string(what) + ": " + errno_text(e)};
  };
  const char* p = bytes.data();
  std::size_t left = bytes.size();
  while (left > 0) {
    const ssize_t n = traced_write(file.get(), p, left);
    if (n < 0 && errno == EINTR) continue;
    if (n <= 0) return fail("cannot write", n < 0 ? errno : EIO);
    p += n;
    left -= static_cast<std::size_t>(n);
  }
  if (traced_fsync(file.get()) != 0) return fail("cannot flush", errno);
  if (!file.close()) return fail("cannot close", errno);
  return tmp;
}

result<bool> replace_file(const fs::path& dir, const std::string& name, const std::string& bytes,
                          unsigned mode) {
  auto tmp = write_temporary(dir, name, bytes, mode);
  if (!tmp) return error{name + ": " + tmp.message()};
  std::error_code ec;
  traced_rename(*tmp, dir / name, ec);
  if (ec) {
    std::error_code ignored;
    fs::remove(*tmp, ignored);
    return error{name + ": cannot replace: " + ec.message()};
  }
  if (!sync_folder(dir)) return error{name + ": cannot flush its folder: " + errno_text(errno)};
  return true;
}

bool sync_folder(const fs::path& dir) {
  file_descriptor folder(::open(dir.c_str(), O_RDONLY | O_DIRECTORY | O_CLOEXEC));
  if (folder.get() < 0 || ::fsync(folder.get()) != 0) return false;
  record_folder_sync(dir);
  return true;
}

}  // namespace roomcast::common
