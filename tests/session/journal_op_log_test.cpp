#include "server/session/journal_op_log.hpp"

#include <gtest/gtest.h>

#include <fstream>
#include <limits>
#include <sstream>

#include "tests/test_support.hpp"

namespace roomcast::server {
namespace {

namespace fs = std::filesystem;
using roomcast::test::read_file;
using roomcast::test::temp_dir;

// The op log of a session alone, on a journal in a temporary folder.
class JournalOpLog : public ::testing::Test {
 protected:
  JournalOpLog() : persistence_("lobby", dir_.path(), nullptr), log_(persistence_) {}

  void attach() {
    auto store = level::session_store::open(folder());
    ASSERT_TRUE(store) << store.message();
    persistence_.attach(std::move(*store), 1000, "", 0, nullptr);
  }
  fs::path folder() const { return dir_.path() / "state" / "lobby"; }
  std::string journal() {
    persistence_.drain();
    return read_file(folder() / "journal");
  }
  static level::journal_record record(std::uint64_t op_seq, std::optional<std::uint32_t> re) {
    return {op_seq, "c1", boost::json::object{{"op", "set_ambient"}, {"ambient", 0.5}}, re, "", 0, ""};
  }

  temp_dir dir_;
  session_persistence persistence_;
  journal_op_log log_;
};

TEST_F(JournalOpLog, DecidesHereAndWritesEachOpWithoutTheClientsSeq) {
  attach();
  EXPECT_TRUE(log_.decides_here());
  EXPECT_FALSE(log_.append(record(1, 12)));
  // After a restart nobody waits for an answer: the journal keeps no seq.
  EXPECT_EQ(journal(), level::journal_line(record(1, std::nullopt)));
  EXPECT_EQ(log_.durable_seq(), 1u);  // drained: the disk holds op 1
  EXPECT_TRUE(log_.read_only().empty());
}

TEST_F(JournalOpLog, WithoutAStoreOpsLiveInMemory) {
  EXPECT_FALSE(log_.append(record(1, std::nullopt)));
  EXPECT_FALSE(log_.new_level(2, level::level_doc{}, std::nullopt, "c1"));
  // Nothing waits for a disk.
  EXPECT_EQ(log_.durable_seq(), std::numeric_limits<std::uint64_t>::max());
}

TEST_F(JournalOpLog, AStoreThatCannotBeHadRefusesEveryOpAsReadOnly) {
  persistence_.attach(nullptr, 1000, "the state folder is not writable", 0, nullptr);
  const auto refused = log_.append(record(1, std::nullopt));
  ASSERT_TRUE(refused);
  EXPECT_EQ(refused->kind, error_kind::read_only);
  EXPECT_EQ(refused->message, log_.read_only());
  EXPECT_NE(refused->message.find("the state folder is not writable"), std::string::npos);
  const auto level_refused = log_.new_level(2, level::level_doc{}, std::nullopt, "c1");
  ASSERT_TRUE(level_refused);
  EXPECT_EQ(level_refused->kind, error_kind::read_only);
}

}  // namespace
}  // namespace roomcast::server
