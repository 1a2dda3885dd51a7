// The fleet's op log and lease against a real redis-server: the rules the
// scripts keep (only the lease's holder writes, ops follow each other, a
// snapshot and the log read together) and what survives Redis being killed.
#include "server/fleet/session_log.hpp"

#include <gtest/gtest.h>

#include "level/level.hpp"
#include "tests/fleet/redis_process.hpp"
#include "tests/test_support.hpp"

namespace roomcast::fleet {
namespace {

namespace json = boost::json;
using std::chrono::milliseconds;

level::journal_record record(std::uint64_t seq, double x) {
  return {
      seq, "rc1-c1", json::object{{"op", "update_model"}, {"id", "m1"}, {"position", json::array{x, 0, 0}}},
      7,   "",       0,
      ""};
}

std::string snapshot_at(std::uint64_t seq, const std::string& name) {
  level::level_doc level;
  level.name = name;
  return level::snapshot_text(seq, std::nullopt, level);
}

class session_log_test : public ::testing::Test {
 protected:
  void SetUp() override {
    if (!test::have_redis_server()) GTEST_SKIP() << "redis-server is not installed";
    redis_ = std::make_unique<test::redis_process>(dir_.path() / "redis");
    conn_ = std::make_unique<redis_connection>(redis_->address(), milliseconds(2000));
  }

  test::temp_dir dir_;
  std::unique_ptr<test::redis_process> redis_;
  std::unique_ptr<redis_connection> conn_;
};

TEST(redis_url, parses_host_and_port_and_refuses_the_rest) {
  auto a = parse_redis_url("redis://127.0.0.1:6380");
  ASSERT_TRUE(a) << a.message();
  EXPECT_EQ(a->host, "127.0.0.1");
  EXPECT_EQ(a->port, 6380);
  auto d = parse_redis_url("redis://cache.internal");
  ASSERT_TRUE(d);
  EXPECT_EQ(d->port, 6379);
  EXPECT_FALSE(parse_redis_url("http://x:1"));
  EXPECT_FALSE(parse_redis_url("redis://x:0"));
  EXPECT_FALSE(parse_redis_url("redis://x:99999"));
  EXPECT_FALSE(parse_redis_url("redis://:6379"));
  EXPECT_FALSE(parse_redis_url("redis://user@x:1"));
}

TEST_F(session_log_test, a_session_is_made_once_and_loads_with_its_log) {
  session_log log(*conn_, "lobby");
  auto made = log.create("ed", "vi", snapshot_at(0, "hall"), 1234);
  ASSERT_TRUE(made) << made.message();
  EXPECT_TRUE(*made);
  auto again = log.create("other", "other", snapshot_at(0, "elsewhere"), 1);
  ASSERT_TRUE(again);
  EXPECT_FALSE(*again);

  auto l = log.acquire("rc1");
  ASSERT_TRUE(l && *l);
  for (std::uint64_t s = 1; s <= 3; ++s) {
    auto r = log.append(**l, record(s, double(s)), "");
    ASSERT_TRUE(r) << r.message();
    EXPECT_EQ(*r, refusal::none);
  }
  auto loaded = log.load();
  ASSERT_TRUE(loaded && *loaded) << (loaded ? "none" : loaded.message());
  const level::stored_session& s = (*loaded)->session;
  EXPECT_EQ(s.name, "lobby");
  EXPECT_EQ(s.editor_token, "ed");
  EXPECT_EQ(s.level.name, "hall");
  EXPECT_EQ((*loaded)->clock_ms, 1234);
  ASSERT_EQ(s.records.size(), 3u);
  EXPECT_EQ(s.records[2].op_seq, 3u);
  EXPECT_EQ(s.records[2].op, record(3, 3).op);

  auto names = list_sessions(*conn_);
  ASSERT_TRUE(names);
  EXPECT_EQ(*names, std::vector<std::string>{"lobby"});
  auto none = session_log(*conn_, "nobody").load();
  ASSERT_TRUE(none);
  EXPECT_FALSE(*none);
}

TEST_F(session_log_test, a_new_link_replaces_one_role_and_counts_the_version) {
  session_log log(*conn_, "lobby");
  auto none = log.regenerate_token(true, "x");
  EXPECT_FALSE(none) << "no session, no link";
  ASSERT_TRUE(log.create("ed", "vi", snapshot_at(0, "hall"), 1));
  auto before = log.tokens();
  ASSERT_TRUE(before) << before.message();
  EXPECT_EQ(before->editor, "ed");
  EXPECT_EQ(before->viewer, "vi");
  EXPECT_EQ(before->version, 0u);
  // Two nodes, each with the tokens it had, regenerate the two roles: both
  // new tokens are kept.
  redis_connection other(redis_->address(), milliseconds(2000));
  session_log b(other, "lobby");
  auto v = log.regenerate_token(false, "vi2");
  ASSERT_TRUE(v) << v.message();
  EXPECT_EQ(v->editor, "ed");
  EXPECT_EQ(v->viewer, "vi2");
  EXPECT_EQ(v->version, 1u);
  auto e = b.regenerate_token(true, "ed2");
  ASSERT_TRUE(e) << e.message();
  EXPECT_EQ(e->editor, "ed2");
  EXPECT_EQ(e->viewer, "vi2");
  EXPECT_EQ(e->version, 2u);
  auto after = log.tokens();
  ASSERT_TRUE(after);
  EXPECT_EQ(after->editor, "ed2");
  EXPECT_EQ(after->viewer, "vi2");
  EXPECT_EQ(after->version, 2u);
  auto loaded = log.load();
  ASSERT_TRUE(loaded && *loaded);
  EXPECT_EQ((*loaded)->session.editor_token, "ed2");
  EXPECT_EQ((*loaded)->session.viewer_token, "vi2");
}

TEST_F(session_log_test, ops_must_follow_each_other) {
  session_log log(*conn_, "s");
  ASSERT_TRUE(log.create("e", "v", snapshot_at(0, "x"), 0));
  auto l = log.acquire("rc1");
  ASSERT_TRUE(l && *l);
  EXPECT_EQ(*log.append(**l, record(1, 1), ""), refusal::none);
  EXPECT_EQ(*log.append(**l, record(1, 9), ""), refusal::out_of_order);  // twice
  EXPECT_EQ(*log.append(**l, record(3, 9), ""), refusal::out_of_order);  // a gap
  auto loaded = log.load();
  ASSERT_EQ((*loaded)->session.records.size(), 1u);
  EXPECT_EQ((*loaded)->session.records[0].op, record(1, 1).op);
}

TEST_F(session_log_test, only_the_lease_holder_writes_and_a_new_owner_gets_a_new_epoch) {
  session_log log(*conn_, "s");
  ASSERT_TRUE(log.create("e", "v", snapshot_at(0, "x"), 0));
  auto first = log.acquire("rc1");
  ASSERT_TRUE(first && *first);
  auto second = log.acquire("rc2");
  ASSERT_TRUE(second);
  EXPECT_FALSE(*second) << "the lease is held";
  EXPECT_EQ(*log.append(**first, record(1, 1), ""), refusal::none);

  // The lease lapses (the owner stopped renewing): rc2 takes it, and rc1's
  // writes are refused from then on, whatever it thinks.
  ASSERT_TRUE(conn_->command({"PEXPIRE", session_keys("s").lease, "1"}));
  std::optional<lease> taken;
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(5);
  while (!taken && std::chrono::steady_clock::now() < deadline) {
    auto t = log.acquire("rc2");
    ASSERT_TRUE(t);
    taken = *t;
  }
  ASSERT_TRUE(taken);
  EXPECT_GT(taken->epoch, (*first)->epoch);
  EXPECT_EQ(*log.append(**first, record(2, 2), ""), refusal::fenced);
  EXPECT_FALSE(*log.renew(**first));
  EXPECT_EQ(*log.snapshot(**first, 1, snapshot_at(1, "old")), refusal::fenced);
  EXPECT_EQ(*log.append(*taken, record(2, 2), ""), refusal::none);
  EXPECT_TRUE(*log.renew(*taken));
  auto h = log.holder();
  ASSERT_TRUE(h && *h);
  EXPECT_EQ(**h, taken->value());
  EXPECT_FALSE(*log.release(**first));
  EXPECT_TRUE(*log.release(*taken));
  EXPECT_FALSE(*log.holder());
}

TEST_F(session_log_test, a_snapshot_trims_the_log_and_loads_with_what_follows_it) {
  session_log log(*conn_, "s");
  ASSERT_TRUE(log.create("e", "v", snapshot_at(0, "x"), 0));
  auto l = **log.acquire("rc1");
  for (std::uint64_t s = 1; s <= 5; ++s) ASSERT_EQ(*log.append(l, record(s, double(s)), ""), refusal::none);
  EXPECT_EQ(*log.snapshot(l, 6, snapshot_at(6, "ahead")), refusal::out_of_order) << "op 6 is not in the log";
  EXPECT_EQ(*log.snapshot(l, 3, snapshot_at(3, "at3")), refusal::none);
  auto loaded = log.load();
  ASSERT_TRUE(loaded && *loaded);
  EXPECT_EQ((*loaded)->session.op_seq, 3u);
  EXPECT_EQ((*loaded)->session.level.name, "at3");
  ASSERT_EQ((*loaded)->session.records.size(), 2u);
  EXPECT_EQ((*loaded)->session.records[0].op_seq, 4u);
  auto after = log.read_after(1, 100);
  ASSERT_TRUE(after);
  ASSERT_FALSE(after->empty());
  EXPECT_EQ(after->front().op_seq, 4u) << "ops 2 and 3 were trimmed: a reader at 1 must load again";

  EXPECT_EQ(*log.load_level(l, 6, snapshot_at(6, "next"), "rc1-c1"), refusal::none);
  auto next = log.load();
  EXPECT_EQ((*next)->session.op_seq, 6u);
  EXPECT_EQ((*next)->session.level.name, "next");
  EXPECT_TRUE((*next)->session.records.empty());
  auto marker = log.read_after(5, 10);
  ASSERT_EQ(marker->size(), 1u);
  EXPECT_EQ(marker->front().op.at("op"), "load_level");
}

TEST_F(session_log_test, the_inbox_carries_edits_and_the_cursor_moves_with_what_the_owner_handled) {
  session_log log(*conn_, "s");
  ASSERT_TRUE(log.create("e", "v", snapshot_at(0, "x"), 0));
  auto l = **log.acquire("rc1");
  inbox_entry e{"", "rc2", "rc2-c4", "Ann", json::object{{"op", "add_light"}}, 17, ""};
  auto id = log.push_inbox(e);
  ASSERT_TRUE(id) << id.message();
  auto read = conn_->command({"XRANGE", session_keys("s").inbox, "-", "+"});
  ASSERT_TRUE(read);
  auto entries = stream_entries(*read);
  ASSERT_EQ(entries.size(), 1u);
  auto parsed = parse_inbox(entries[0]);
  ASSERT_TRUE(parsed) << parsed.message();
  EXPECT_EQ(parsed->client, "rc2-c4");
  EXPECT_EQ(parsed->name, "Ann");
  EXPECT_EQ(parsed->re, 17u);
  EXPECT_EQ(parsed->op, e.op);
  EXPECT_EQ(*log.cursor(), "0-0");
  ASSERT_EQ(*log.append(l, record(1, 1), *id), refusal::none);
  EXPECT_EQ(*log.cursor(), *id);
  auto second = log.push_inbox(e);
  ASSERT_TRUE(log.push_outbox("rc2", {"", "rc2-c4", R"({"type":"error"})"}, *second));
  EXPECT_EQ(*log.cursor(), *second);
}

TEST_F(session_log_test, the_inbox_is_read_after_an_entry_in_order) {
  session_log log(*conn_, "s");
  ASSERT_TRUE(log.create("e", "v", snapshot_at(0, "x"), 0));
  std::vector<std::string> ids;
  for (std::uint32_t re = 1; re <= 5; ++re)
    ids.push_back(*log.push_inbox({"", "rc2", "rc2-c1", "Ann", json::object{{"op", "undo"}}, re, ""}));
  for (std::size_t i = 1; i < ids.size(); ++i) {
    EXPECT_TRUE(stream_id_after(ids[i], ids[i - 1]));
    EXPECT_FALSE(stream_id_after(ids[i - 1], ids[i]));
  }
  EXPECT_FALSE(stream_id_after(ids[0], ids[0]));
  EXPECT_TRUE(stream_id_after("10-0", "9-5")) << "numbers, not text";
  EXPECT_TRUE(stream_id_after(ids[0], "0-0"));
  auto all = log.inbox_after("0-0", 100);
  ASSERT_TRUE(all) << all.message();
  ASSERT_EQ(all->size(), 5u);
  auto rest = log.inbox_after(ids[1], 2);
  ASSERT_TRUE(rest) << rest.message();
  ASSERT_EQ(rest->size(), 2u);
  EXPECT_EQ((*rest)[0].id, ids[2]);
  EXPECT_EQ((*rest)[0].re, 3u);
  EXPECT_EQ((*rest)[1].id, ids[3]);
  EXPECT_TRUE(log.inbox_after(ids[4], 100)->empty());
}

TEST_F(session_log_test, every_acknowledged_op_survives_redis_being_killed) {
  session_log log(*conn_, "s");
  ASSERT_TRUE(log.create("e", "v", snapshot_at(0, "x"), 0));
  auto l = **log.acquire("rc1");
  for (std::uint64_t s = 1; s <= 50; ++s) ASSERT_EQ(*log.append(l, record(s, double(s)), ""), refusal::none);
  redis_->kill();
  EXPECT_FALSE(log.append(l, record(51, 51), "")) << "Redis is down: an error, not a refusal";
  redis_->start();
  auto loaded = log.load();  // the connection is made again
  ASSERT_TRUE(loaded && *loaded) << (loaded ? "none" : loaded.message());
  ASSERT_EQ((*loaded)->session.records.size(), 50u);
  for (std::uint64_t s = 1; s <= 50; ++s)
    EXPECT_EQ((*loaded)->session.records[s - 1].op, record(s, double(s)).op);
}

}  // namespace
}  // namespace roomcast::fleet
