#include "server/session/session_persistence.hpp"

#include <gtest/gtest.h>

#include <fstream>
#include <mutex>
#include <sstream>
#include <vector>

#include "tests/test_support.hpp"

namespace roomcast::server {
namespace {

namespace fs = std::filesystem;
using roomcast::test::temp_dir;

std::string read_all(const fs::path& p) {
  std::ifstream in(p, std::ios::binary);
  std::stringstream s;
  s << in.rdbuf();
  return s.str();
}

// Persistence into a session folder in a temporary folder, which counts the
// times editing turned off.
class Persistence : public ::testing::Test {
 protected:
  Persistence()
      : persistence_("lobby", dir_.path(), [this](const std::string& why) { offs_.push_back(why); }) {
    level_.name = "lab";
  }

  void attach(std::size_t snapshot_every) {
    auto store = level::session_store::open(folder());
    ASSERT_TRUE(store) << store.message();
    persistence_.attach(std::move(*store), snapshot_every, "", 0,
                        [this](std::uint64_t durable, const std::string& error) {
                          std::lock_guard lock(mutex_);
                          flushes_.push_back({durable, error});
                        });
  }
  fs::path folder() const { return dir_.path() / "state" / "lobby"; }
  // The journal once everything handed over is on the disk.
  std::string journal() {
    persistence_.drain();
    return read_all(folder() / "journal");
  }
  level::journal_record record(std::uint64_t op_seq) const {
    return {op_seq, "c1", boost::json::object{{"op", "set_ambient"}, {"ambient", 0.5}}, std::nullopt, "",
            0,      ""};
  }
  // Op number op_seq as the session writes it: the record, then the snapshot policy.
  bool op(std::uint64_t op_seq) {
    if (!persistence_.append(record(op_seq))) return false;
    persistence_.after_op(op_seq, level_, level_file_);
    return true;
  }

  temp_dir dir_;
  std::vector<std::string> offs_;
  std::mutex mutex_;
  std::vector<std::pair<std::uint64_t, std::string>> flushes_;  // what the flusher's thread said
  session_persistence persistence_;
  level::level_doc level_;
  std::optional<fs::path> level_file_ = dir_.path() / "sub" / "lab.json";
};

TEST_F(Persistence, EachOpIsOneJournalLine) {
  attach(10);
  ASSERT_TRUE(op(1));
  ASSERT_TRUE(op(2));
  EXPECT_EQ(journal(), level::journal_line(record(1)) + level::journal_line(record(2)));
  EXPECT_EQ(persistence_.durable_seq(), 2u);
  EXPECT_TRUE(offs_.empty());
  EXPECT_TRUE(persistence_.read_only().empty());
  // The flusher's thread said so, once per flush, with no error.
  std::lock_guard lock(mutex_);
  ASSERT_FALSE(flushes_.empty());
  EXPECT_EQ(flushes_.back(), (std::pair<std::uint64_t, std::string>{2, ""}));
}

TEST_F(Persistence, ASnapshotReplacesTheJournalEveryNRecords) {
  attach(3);
  ASSERT_TRUE(op(1));
  ASSERT_TRUE(op(2));
  persistence_.drain();
  EXPECT_FALSE(fs::exists(folder() / "snapshot.json"));
  ASSERT_TRUE(op(3));
  EXPECT_EQ(journal(), "");
  ASSERT_TRUE(op(4));
  EXPECT_EQ(journal(), level::journal_line(record(4)));
  persistence_.write_meta("e", "v");
  auto stored = level::read_session_folder(folder());
  ASSERT_TRUE(stored) << stored.message();
  EXPECT_EQ(stored->op_seq, 3u);
  EXPECT_EQ(stored->level_file, "sub/lab.json");  // relative to the levels folder
  EXPECT_EQ(stored->level.name, "lab");
  ASSERT_EQ(stored->records.size(), 1u);
  EXPECT_EQ(stored->records[0].op_seq, 4u);
}

TEST_F(Persistence, ACleanStopLeavesAnEmptyJournal) {
  attach(100);
  ASSERT_TRUE(op(1));
  persistence_.at_stop(1, level_, std::nullopt);
  EXPECT_EQ(journal(), "");
  persistence_.write_meta("e", "v");
  auto stored = level::read_session_folder(folder());
  ASSERT_TRUE(stored) << stored.message();
  EXPECT_EQ(stored->op_seq, 1u);
  EXPECT_FALSE(stored->level_file);  // a bare OBJ's level has no file
}

TEST_F(Persistence, WithoutAStoreEditsLiveInMemory) {
  EXPECT_FALSE(persistence_.stored());
  EXPECT_TRUE(op(1));
  EXPECT_TRUE(persistence_.write_snapshot(1, level_, level_file_));
  EXPECT_TRUE(persistence_.write_meta("e", "v"));
  EXPECT_TRUE(offs_.empty());
}

TEST_F(Persistence, NoStoreTurnsEditingOffSayingWhy) {
  persistence_.attach(nullptr, 10, "the state folder is full", 0, nullptr);
  ASSERT_EQ(offs_.size(), 1u);
  EXPECT_EQ(offs_[0], persistence_.read_only());
  EXPECT_NE(offs_[0].find("editing is off in session lobby"), std::string::npos) << offs_[0];
  EXPECT_NE(offs_[0].find("(the state folder is full)"), std::string::npos) << offs_[0];
  EXPECT_FALSE(op(1));
  EXPECT_FALSE(persistence_.write_snapshot(1, level_, level_file_));
}

TEST_F(Persistence, ASnapshotThatCannotBeWrittenTurnsEditingOffOnce) {
  attach(10);
  ASSERT_TRUE(op(1));
  persistence_.drain();
  fs::remove_all(folder());
  // Handed over, the snapshot fails on the flusher's thread: op 2 is never
  // on the disk, and editing turns off when the session hears of it.
  EXPECT_TRUE(persistence_.write_snapshot(2, level_, level_file_));
  persistence_.drain();
  EXPECT_EQ(persistence_.durable_seq(), 1u);
  ASSERT_EQ(offs_.size(), 1u);
  EXPECT_NE(offs_[0].find("the snapshot cannot be written"), std::string::npos) << offs_[0];
  // Nothing more is taken once editing is off.
  EXPECT_FALSE(persistence_.write_snapshot(2, level_, level_file_));
  EXPECT_FALSE(op(3));
  persistence_.at_stop(2, level_, level_file_);
  EXPECT_EQ(offs_.size(), 1u);
}

}  // namespace
}  // namespace roomcast::server
