#pragma once

#include <sys/types.h>

#include <atomic>
#include <cstdint>
#include <filesystem>
#include <functional>
#include <string>
#include <system_error>

namespace roomcast::common {

// A test mode of the file layer: every step by which roomcast makes a file
// durable (creating it, writing, cutting, flushing it, renaming, flushing a
// folder) goes through the traced_ functions below, which a test can have
// report each step to a recorder, in order (tests/session/crash_states.cpp builds from
// them the states a power cut could leave). With no recorder, each is the
// system call alone and one relaxed atomic load.

struct file_event {
  enum class kind { create, write, truncate, sync, rename, sync_folder };
  kind what = kind::write;
  std::uint64_t inode = 0;   // the file written, cut, flushed or created
  std::string path;          // create: the new file; rename: its source; sync_folder: the folder
  std::string to;            // rename: the target
  std::uint64_t offset = 0;  // write: where it starts; truncate: the new size
  std::string bytes;         // write: what it wrote (as far as it got)
};
using file_recorder = std::function<void(const file_event&)>;

// Installs the recorder (nullptr: none); it may be called from any thread,
// one event at a time. Test only: set it before the writes to trace start
// and clear it after they end.
void set_file_recorder(file_recorder* recorder);

namespace detail {
extern std::atomic<file_recorder*> recorder;
}
inline bool file_recording() {
  return detail::recorder.load(std::memory_order_relaxed) != nullptr;
}

// open(2); a file it creates is reported.
int traced_open(const char* path, int flags, unsigned mode);
// write(2), reported with where it wrote.
ssize_t traced_write(int fd, const void* bytes, std::size_t size);
int traced_ftruncate(int fd, off_t size);
int traced_fsync(int fd);
int traced_fdatasync(int fd);
// std::filesystem::rename.
void traced_rename(const std::filesystem::path& from, const std::filesystem::path& to, std::error_code& ec);
// Reported after a folder's fsync succeeded.
void record_folder_sync(const std::filesystem::path& dir);

}  // namespace roomcast::common
