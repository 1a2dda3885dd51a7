#include "common/file_trace.hpp"

#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>

#include <mutex>

namespace roomcast::common {

namespace detail {
std::atomic<file_recorder*> recorder{nullptr};
}

namespace {

std::mutex record_mutex;

void report(file_event e) {
  std::lock_guard lock(record_mutex);
  if (file_recorder* r = detail::recorder.load()) (*r)(e);
}

std::uint64_t inode_of(int fd) {
  struct stat st {};
  return ::fstat(fd, &st) == 0 ? std::uint64_t(st.st_ino) : 0;
}

}  // namespace

void set_file_recorder(file_recorder* recorder) {
  std::lock_guard lock(record_mutex);
  detail::recorder.store(recorder);
}

int traced_open(const char* path, int flags, unsigned mode) {
  if (!file_recording()) return ::open(path, flags, mode);
  struct stat st {};
  const bool existed = ::stat(path, &st) == 0;
  const int fd = ::open(path, flags, mode);
  if (fd >= 0 && !existed && (flags & O_CREAT))
    report({file_event::kind::create, inode_of(fd), path, {}, 0, {}});
  return fd;
}

ssize_t traced_write(int fd, const void* bytes, std::size_t size) {
  if (!file_recording()) return ::write(fd, bytes, size);
  // The record holds the write at its place, however the file was opened.
  std::lock_guard lock(record_mutex);
  struct stat st {};
  off_t at = ::lseek(fd, 0, SEEK_CUR);
  if ((::fcntl(fd, F_GETFL) & O_APPEND) && ::fstat(fd, &st) == 0) at = st.st_size;
  const ssize_t n = ::write(fd, bytes, size);
  if (n > 0)
    if (file_recorder* r = detail::recorder.load())
      (*r)({file_event::kind::write,
            inode_of(fd),
            {},
            {},
            std::uint64_t(at),
            std::string(static_cast<const char*>(bytes), std::size_t(n))});
  return n;
}

int traced_ftruncate(int fd, off_t size) {
  const int rc = ::ftruncate(fd, size);
  if (rc == 0 && file_recording())
    report({file_event::kind::truncate, inode_of(fd), {}, {}, std::uint64_t(size), {}});
  return rc;
}

int traced_fsync(int fd) {
  const int rc = ::fsync(fd);
  if (rc == 0 && file_recording()) report({file_event::kind::sync, inode_of(fd), {}, {}, 0, {}});
  return rc;
}

int traced_fdatasync(int fd) {
  const int rc = ::fdatasync(fd);
  if (rc == 0 && file_recording()) report({file_event::kind::sync, inode_of(fd), {}, {}, 0, {}});
  return rc;
}

void traced_rename(const std::filesystem::path& from, const std::filesystem::path& to, std::error_code& ec) {
  std::filesystem::rename(from, to, ec);
  if (!ec && file_recording()) report({file_event::kind::rename, 0, from.string(), to.string(), 0, {}});
}

void record_folder_sync(const std::filesystem::path& dir) {
  if (file_recording()) report({file_event::kind::sync_folder, 0, dir.string(), {}, 0, {}});
}

}  // namespace roomcast::common
