#pragma once

#include <cstdint>
#include <filesystem>
#include <map>
#include <random>
#include <string>
#include <vector>

#include "common/file_trace.hpp"

namespace roomcast::test {

// What a power cut could leave of the files a run wrote, in the spirit of
// ALICE and CrashMonkey: fed the file layer's events (common/file_trace.hpp)
// in order, it knows at each point what is surely on the disk (what was
// flushed) and what may or may not be (writes and cuts since a file's last
// flush, entries made or renamed in a folder since the folder's last flush).
// A state keeps, of each file, a prefix of its unflushed writes (the last
// one possibly cut short), and of each folder a prefix of its unflushed
// entry changes; a renamed file's entry can so survive without its data.
// Folders themselves are taken to exist.
class crash_model {
 public:
  using disk = std::map<std::string, std::string>;  // path -> contents

  // A file that was on the disk before the run (contents and entry flushed).
  void add_existing(const std::filesystem::path& file);
  void apply(const common::file_event& e);
  // Distinct states a cut now could leave: all flushed only, everything, each
  // file or folder alone at each of its prefixes (the rest none or all), and
  // `random_states` random mixes.
  std::vector<disk> states(std::size_t random_states, std::mt19937& rng) const;

 private:
  struct file_op {
    bool truncate = false;
    std::uint64_t offset = 0;  // a write's start, a cut's size
    std::string bytes;
  };
  struct file_node {
    std::string durable;
    std::vector<file_op> pending;
  };
  struct entry_op {
    std::string from;  // empty: a new file
    std::string to;
    int node = -1;
  };
  struct folder {
    std::map<std::string, int> durable, current;
    std::vector<entry_op> pending;
  };
  // How much of one file's or folder's unflushed changes a state keeps.
  struct unit {
    bool is_file = true;
    int node = -1;          // a file's
    std::string folder;     // a folder's
    std::size_t count = 0;  // changes pending
  };
  struct keep {
    std::size_t ops = 0;              // a prefix of the pending changes
    std::size_t last_cut = SIZE_MAX;  // bytes kept of the last write kept, when it is cut short
  };

  static void apply_op(std::string& content, const file_op& op, std::size_t cut);
  std::vector<keep> options(const unit& u) const;
  disk build(const std::vector<unit>& units, const std::vector<keep>& kept) const;

  std::vector<file_node> nodes_;
  std::map<std::uint64_t, int> by_inode_;
  std::map<std::string, folder> folders_;
};

}  // namespace roomcast::test
