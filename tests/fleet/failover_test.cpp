// Fleet mode when things fail (docs/scale-out.md "Failures"): real nodes as
// child processes sharing a real redis-server, killed (SIGKILL), paused
// (SIGSTOP) and restarted while editors send 20 ops/s. Whatever happens,
// every op a client got `applied` for is in the log at its number, the log
// has no gap and no op twice, and exactly one node owns the session.
//
// The recovery times are printed, not asserted (they depend on the machine
// and the build). ROOMCAST_FLEET_BENCH=1 also runs the replica lag
// measurement (p50/p99 of the time from the owner's client seeing `applied`
// to a replica's client seeing it).
#include <signal.h>

#include <gtest/gtest.h>

#include <algorithm>
#include <cstdio>
#include <cstdlib>
#include <map>
#include <memory>
#include <thread>

#include <boost/json.hpp>

#include "server/fleet/session_log.hpp"
#include "server/stream/frame_header.hpp"
#include "tests/e2e/child_server.hpp"
#include "tests/e2e/peer.hpp"
#include "tests/e2e/server_test_support.hpp"
#include "tests/fleet/redis_process.hpp"

namespace roomcast::server {
namespace {

namespace json = boost::json;
using namespace std::chrono_literals;
using clock = std::chrono::steady_clock;
using test::child_server;
using test::text;

double ms_between(clock::time_point from, clock::time_point to) {
  return std::chrono::duration<double, std::milli>(to - from).count();
}

// A client of one node that edits (an update_model of m1 to a position of
// its own every period) and turns (so frames keep coming whether or not the
// edits are applied), acks frames and notes when frames and answers arrive.
class editor {
 public:
  editor(std::uint16_t port, const std::string& token, bool edits = true, int width = 64, int height = 48)
      : ws_(port), edits_(edits) {
    if (auto w = ws_.join(token, width, height)) welcome = *w;
    id = text(welcome, "client_id");
  }

  struct ack {
    int seq = 0;
    std::uint64_t op_seq = 0;
    clock::time_point at;
  };

  // Edits and turns every `every` for `period` (or until the connection
  // ends), reading what comes in between.
  void run(std::chrono::milliseconds period, std::chrono::milliseconds every = 50ms) {
    const auto end = clock::now() + period;
    auto next_send = clock::now();
    while (!closed && clock::now() < end) {
      if (clock::now() >= next_send) {
        send_edit();
        ws_.send(R"({"type":"look","dyaw":3,"dpitch":0})");
        next_send += every;
      }
      read_for(std::min(next_send, end) - clock::now());
    }
  }

  // Reads until nothing has come for `quiet` (bounded by test::long_wait).
  void drain(std::chrono::milliseconds quiet = 1000ms) {
    const auto end = clock::now() + test::long_wait;
    while (!closed && clock::now() < end)
      if (!read_one(quiet)) return;
  }

  // The first ack or frame after `t`, if any.
  std::optional<clock::time_point> first_ack_after(clock::time_point t) const {
    for (const ack& a : acked)
      if (a.at > t) return a.at;
    return std::nullopt;
  }
  std::optional<clock::time_point> first_frame_after(clock::time_point t) const {
    auto it = std::upper_bound(frames.begin(), frames.end(), t);
    return it == frames.end() ? std::nullopt : std::optional(*it);
  }
  // Edits sent that got neither `applied` nor an error.
  std::vector<int> unanswered() const {
    std::vector<int> out;
    for (const auto& [seq, pos] : sent)
      if (!answered.count(seq)) out.push_back(seq);
    return out;
  }

  json::object welcome;
  std::string id;
  std::map<int, json::array> sent;  // seq -> the position it asked for
  std::map<int, clock::time_point> sent_at;
  std::map<int, std::string> answered;  // seq -> "applied" or the error's code
  std::vector<ack> acked;
  std::map<std::uint64_t, clock::time_point> applied_at;  // anyone's op -> when it came
  std::vector<clock::time_point> frames;
  bool closed = false;

 private:
  void send_edit() {
    if (!edits_) return;
    const int seq = ++seq_;
    // A position no other edit asks for, in whole numbers (exact in JSON).
    json::array pos{seq % 16, 0, seq / 16};
    sent[seq] = pos;
    sent_at[seq] = clock::now();
    ws_.send(json::serialize(json::object{
        {"type", "edit"}, {"seq", seq}, {"op", "update_model"}, {"id", "m1"}, {"position", pos}}));
  }

  void read_for(clock::duration d) {
    const auto end = clock::now() + d;
    while (!closed && clock::now() < end)
      if (!read_one(std::chrono::duration_cast<std::chrono::milliseconds>(end - clock::now()) + 1ms)) return;
  }

  // One message; false when none came in `timeout`.
  bool read_one(std::chrono::milliseconds timeout) {
    auto m = ws_.next(timeout);
    if (!m) {
      if (ws_.wait_closed(0ms)) closed = true;
      return false;
    }
    const auto now = clock::now();
    if (m->binary) {
      const auto* bytes = reinterpret_cast<const std::uint8_t*>(m->data.data());
      if (auto h = read_frame_header({bytes, m->data.size()})) ws_.ack(h->frame);
      frames.push_back(now);
      return true;
    }
    boost::system::error_code ec;
    json::value v = json::parse(m->data, ec);
    if (ec || !v.is_object()) return true;
    const json::object& o = v.as_object();
    const std::string type = text(o, "type");
    if (type == "applied" && o.contains("op_seq"))
      applied_at.emplace(o.at("op_seq").to_number<std::uint64_t>(), now);
    // Everyone gets `applied` (with its editor's re); an error goes to its sender only.
    const bool mine = o.contains("re") && (type == "error" || (type == "applied" && text(o, "by") == id));
    if (mine) {
      const int seq = o.at("re").to_number<int>();
      if (type == "applied") {
        answered[seq] = "applied";
        acked.push_back({seq, o.at("op_seq").to_number<std::uint64_t>(), now});
      } else {
        answered[seq] = text(o, "code");
      }
    }
    return true;
  }

  test::ws_client ws_;
  bool edits_;
  int seq_ = 0;
};

class failover_test : public ::testing::Test {
 protected:
  void SetUp() override {
    if (!test::have_redis_server()) GTEST_SKIP() << "redis-server is not installed";
    redis_ = std::make_unique<test::redis_process>(scratch_.path() / "redis");
  }

  std::unique_ptr<child_server> node(const std::string& id) {
    return std::make_unique<child_server>(child_server::options{
        site_.levels(), scratch_.path() / ("state-" + id), {"--redis", redis_->url(), "--node-id", id}, {}});
  }

  // roomcast_session_owner for lobby in a node's /metrics: 1, 0, or -1 when absent.
  static int owner_metric(const child_server& n) {
    const std::string body = test::http_request(n.port(), "/metrics").body;
    const std::string key = "roomcast_session_owner{session=\"lobby\"} ";
    const auto at = body.find(key);
    return at == std::string::npos ? -1 : body[at + key.size()] - '0';
  }

  // Waits (bounded) until the node's metric says `want`.
  static bool owner_becomes(const child_server& n, int want) {
    const auto end = clock::now() + test::long_wait;
    while (clock::now() < end) {
      if (owner_metric(n) == want) return true;
      std::this_thread::sleep_for(50ms);
    }
    return false;
  }

  // Who holds lobby's lease in Redis ("<node>/<epoch>"), "" when nobody.
  std::string holder() {
    fleet::redis_connection redis(redis_->address(), 2s);
    auto h = fleet::session_log(redis, "lobby").holder();
    return h && *h ? **h : std::string();
  }

  // The log as Redis has it now: op number -> record. Fails the test when
  // it cannot be read or is not in order (load() checks that each op
  // follows the one before: no gap, none twice).
  std::map<std::uint64_t, level::journal_record> log() {
    fleet::redis_connection redis(redis_->address(), 5s);
    auto loaded = fleet::session_log(redis, "lobby").load();
    EXPECT_TRUE(loaded && *loaded) << (loaded ? "no session" : loaded.message());
    std::map<std::uint64_t, level::journal_record> out;
    if (!loaded || !*loaded) return out;
    std::uint64_t expected = (*loaded)->session.op_seq + 1;
    for (auto& r : (*loaded)->session.records) {
      EXPECT_EQ(r.op_seq, expected++) << "the log's ops follow each other";
      EXPECT_TRUE(out.emplace(r.op_seq, r).second) << "op " << r.op_seq << " twice";
    }
    return out;
  }

  // Every op `e` got `applied` for is in the log at its number, by `e`, with
  // what `e` asked; and no edit of `e` is in the log twice.
  static void expect_acked_in_log(const editor& e,
                                  const std::map<std::uint64_t, level::journal_record>& log) {
    for (const editor::ack& a : e.acked) {
      auto it = log.find(a.op_seq);
      ASSERT_NE(it, log.end()) << "acked op " << a.op_seq << " is not in the log";
      const level::journal_record& r = it->second;
      EXPECT_EQ(r.by, e.id) << "op " << a.op_seq;
      EXPECT_EQ(r.re, std::optional<std::uint32_t>(a.seq)) << "op " << a.op_seq;
      const json::value* pos = r.op.if_contains("position");
      ASSERT_TRUE(pos) << "op " << a.op_seq;
      EXPECT_EQ(*pos, json::value(e.sent.at(a.seq))) << "op " << a.op_seq;
    }
    std::map<std::uint32_t, int> times;
    for (const auto& [seq, r] : log)
      if (r.by == e.id && r.re) ++times[*r.re];
    std::uint32_t last_re = 0;
    for (const auto& [seq, r] : log)
      if (r.by == e.id && r.re) {
        EXPECT_GT(*r.re, last_re) << "op " << seq << ": edit " << *r.re << " of " << e.id << " after edit "
                                  << last_re;
        last_re = std::max(last_re, *r.re);
      }
    for (const auto& [re, n] : times)
      EXPECT_EQ(n, 1) << "edit " << re << " of " << e.id << " is in the log " << n << " times";
  }

  // Edits until one is applied (the session has an owner a moment after
  // the first node opens it).
  static void warm_up(editor& e) {
    const auto end = clock::now() + test::long_wait;
    while (e.acked.empty() && clock::now() < end) e.run(500ms);
    ASSERT_FALSE(e.acked.empty()) << "no edit was applied";
  }

  test::temp_dir scratch_;
  test::tiny_site site_;
  std::unique_ptr<test::redis_process> redis_;
};

TEST_F(failover_test, kill_of_the_owner_loses_no_acknowledged_op_and_the_replica_takes_over) {
  auto a_node = node("rc1");  // makes the session: its owner
  auto b_node = node("rc2");
  ASSERT_TRUE(owner_becomes(*a_node, 1));
  editor ed(b_node->port(), b_node->editor_token());
  ASSERT_FALSE(ed.id.empty());
  warm_up(ed);

  // A viewer of the dead node reconnects to the survivor, as the page does.
  auto viewer = std::make_unique<test::ws_client>(a_node->port());
  ASSERT_TRUE(viewer->join(a_node->viewer_token()));
  ASSERT_TRUE(viewer->next_frame());
  std::optional<clock::time_point> viewer_frame;
  clock::time_point killed;

  std::thread editing([&] { ed.run(2s); });
  std::this_thread::sleep_for(1s);
  killed = clock::now();
  a_node->kill();
  std::thread reconnect([&] {
    viewer->wait_closed();
    test::ws_client again(b_node->port());
    if (again.join(b_node->viewer_token()) && again.next_frame()) viewer_frame = clock::now();
  });
  editing.join();
  // Edits go on, faster, until the replica owns the session and applies
  // them: those it sent to the owner's inbox meanwhile must come before the
  // ones it applies at once as the new owner.
  const auto end = clock::now() + test::long_wait;
  while (!ed.first_ack_after(killed) && clock::now() < end) ed.run(500ms, 5ms);
  ed.run(1s);
  ed.drain();
  reconnect.join();

  const auto acked_again = ed.first_ack_after(killed);
  const auto frame_again = ed.first_frame_after(killed);
  ASSERT_TRUE(acked_again) << "no edit applied after the owner was killed";
  ASSERT_TRUE(frame_again);
  ASSERT_TRUE(viewer_frame) << "the reconnected viewer got no frame";
  std::printf(
      "owner killed: editor's next frame %.0f ms, reconnected viewer's first frame %.0f ms, "
      "edits applied again %.0f ms; %zu edits sent, %zu applied\n",
      ms_between(killed, *frame_again), ms_between(killed, *viewer_frame), ms_between(killed, *acked_again),
      ed.sent.size(), ed.acked.size());
  EXPECT_EQ(owner_metric(*b_node), 1);
  EXPECT_TRUE(ed.unanswered().empty()) << ed.unanswered().size() << " edits got no answer";
  expect_acked_in_log(ed, log());

  // The killed node comes back: the survivor keeps the session, the
  // newcomer follows it, and its client's edits reach the owner.
  const std::string lease = holder();
  EXPECT_EQ(lease.rfind("rc2/", 0), 0u) << lease;
  a_node = node("rc1");
  editor back(a_node->port(), a_node->editor_token());
  ASSERT_FALSE(back.id.empty());
  back.run(1500ms);
  back.drain();
  EXPECT_EQ(owner_metric(*a_node), 0);
  EXPECT_EQ(owner_metric(*b_node), 1);
  EXPECT_EQ(holder(), lease) << "the same owner, the same epoch";
  EXPECT_FALSE(back.acked.empty());
  expect_acked_in_log(back, log());
}

TEST_F(failover_test, an_owner_killed_and_restarted_at_once_never_makes_two_owners) {
  auto a_node = node("rc1");
  auto b_node = node("rc2");
  ASSERT_TRUE(owner_becomes(*a_node, 1));
  editor ed(b_node->port(), b_node->editor_token());
  warm_up(ed);
  // rc1 comes back while the lease of the rc1 that died still holds.
  const std::string dead_lease = holder();
  ASSERT_EQ(dead_lease.rfind("rc1/", 0), 0u) << dead_lease;
  a_node->kill();
  a_node = node("rc1");
  // Until a node owns the session again, and a while after: never two.
  const auto end = clock::now() + test::long_wait;
  int both = 0, owned_samples = 0;
  while (clock::now() < end && owned_samples < 20) {
    const int a = owner_metric(*a_node), b = owner_metric(*b_node);
    both += (a == 1 && b == 1);
    owned_samples += (a == 1 || b == 1);
    std::this_thread::sleep_for(100ms);
  }
  EXPECT_EQ(both, 0) << "two nodes said they own the session";
  ASSERT_EQ(owned_samples, 20) << "no node took the session over";
  const std::string lease = holder();
  EXPECT_NE(lease, dead_lease) << "a new epoch";
  EXPECT_EQ(owner_metric(*a_node) + owner_metric(*b_node), 1);
  ed.run(1s);
  ed.drain();
  EXPECT_TRUE(ed.unanswered().empty());
  expect_acked_in_log(ed, log());
}

TEST_F(failover_test, a_paused_owner_is_fenced_and_never_writes_after_the_next_one) {
  auto a_node = node("rc1");
  auto b_node = node("rc2");
  ASSERT_TRUE(owner_becomes(*a_node, 1));
  editor ea(a_node->port(), a_node->editor_token());
  editor eb(b_node->port(), b_node->editor_token());
  warm_up(ea);
  warm_up(eb);
  const std::string first_lease = holder();
  ASSERT_EQ(first_lease.rfind("rc1/", 0), 0u) << first_lease;

  // rc1 stops past its lease while both editors go on: rc1's editor's
  // edits wait in its socket; rc2 takes the session over.
  a_node->signal(SIGSTOP);
  const auto stopped = clock::now();
  std::thread a_editing([&] { ea.run(1s); });
  const auto end = clock::now() + test::long_wait;
  while (!eb.first_ack_after(stopped + std::chrono::milliseconds(fleet::lease_ttl)) && clock::now() < end)
    eb.run(500ms);
  a_editing.join();
  const auto taken = eb.first_ack_after(stopped + std::chrono::milliseconds(fleet::lease_ttl));
  ASSERT_TRUE(taken) << "rc2 applied no edit with rc1 paused";
  const std::string second_lease = holder();
  EXPECT_EQ(second_lease.rfind("rc2/", 0), 0u) << second_lease;

  // rc1 goes on, with what its editor sent meanwhile and more.
  a_node->signal(SIGCONT);
  std::thread a_again([&] { ea.run(2s); });
  eb.run(2s);
  a_again.join();
  ea.drain();
  eb.drain();
  std::printf("owner paused: rc2 applied edits again after %.0f ms; rc1's editor: %zu applied, %zu refused\n",
              ms_between(stopped, *taken), ea.acked.size(), ea.answered.size() - ea.acked.size());

  EXPECT_TRUE(owner_becomes(*a_node, 0));
  EXPECT_EQ(owner_metric(*b_node), 1);
  EXPECT_EQ(holder(), second_lease);
  EXPECT_NE(a_node->log().find("no longer owns"), std::string::npos) << "rc1 knows it lost the session";
  EXPECT_TRUE(ea.unanswered().empty()) << ea.unanswered().size() << " edits on rc1 got no answer";
  EXPECT_TRUE(eb.unanswered().empty()) << eb.unanswered().size() << " edits on rc2 got no answer";
  for (const auto& [seq, answer] : ea.answered)
    EXPECT_TRUE(answer == "applied" || answer == "unavailable") << "edit " << seq << ": " << answer;
  const auto records = log();
  expect_acked_in_log(ea, records);
  expect_acked_in_log(eb, records);
  // Every op in the log was acked to its editor: none written that a
  // client was told failed (an append under the old epoch would be one).
  std::size_t acked = ea.acked.size() + eb.acked.size();
  std::size_t by_editors = 0;
  for (const auto& [seq, r] : records) by_editors += (r.by == ea.id || r.by == eb.id);
  EXPECT_EQ(by_editors, acked);
}

TEST_F(failover_test, kill_of_redis_keeps_every_acknowledged_op_and_edits_work_once_it_is_back) {
  auto a_node = node("rc1");
  auto b_node = node("rc2");
  ASSERT_TRUE(owner_becomes(*a_node, 1));
  editor ea(a_node->port(), a_node->editor_token());
  editor eb(b_node->port(), b_node->editor_token());
  warm_up(ea);
  warm_up(eb);

  std::thread a_editing([&] { ea.run(4s); });
  std::thread b_editing([&] { eb.run(4s); });
  std::this_thread::sleep_for(1s);
  redis_->kill();
  std::this_thread::sleep_for(1s);
  redis_->start();
  const auto back = clock::now();
  a_editing.join();
  b_editing.join();
  // Edits go on until both editors' are applied again.
  const auto end = clock::now() + test::long_wait;
  while ((!ea.first_ack_after(back) || !eb.first_ack_after(back)) && clock::now() < end) {
    std::thread a_more([&] { ea.run(500ms); });
    eb.run(500ms);
    a_more.join();
  }
  ea.drain();
  eb.drain();
  ASSERT_TRUE(ea.first_ack_after(back)) << "the owner's editor: no edit applied once Redis was back";
  ASSERT_TRUE(eb.first_ack_after(back)) << "the replica's editor: no edit applied once Redis was back";
  std::printf(
      "redis killed for 1 s: edits applied again %.0f ms (owner) / %.0f ms (replica) after it was back; "
      "refused meanwhile: %zu / %zu\n",
      ms_between(back, *ea.first_ack_after(back)), ms_between(back, *eb.first_ack_after(back)),
      ea.answered.size() - ea.acked.size(), eb.answered.size() - eb.acked.size());
  EXPECT_TRUE(ea.unanswered().empty()) << ea.unanswered().size() << " edits on rc1 got no answer";
  const auto records = log();
  expect_acked_in_log(ea, records);
  expect_acked_in_log(eb, records);
}

// ROOMCAST_FLEET_BENCH=1: a crowded session on two nodes; the owner's client
// edits 300 times at 50 ops/s; the time from its `applied` to a replica
// client's, per op; and the edits' round trips, from a client of the owner
// and from one of the replica (through the inbox, the owner and the log).
TEST_F(failover_test, replica_lag_benchmark) {
  const char* on = std::getenv("ROOMCAST_FLEET_BENCH");
  if (!on || std::string(on) != "1") GTEST_SKIP() << "set ROOMCAST_FLEET_BENCH=1 to measure the replica lag";
  auto a_node = node("rc1");
  auto b_node = node("rc2");
  ASSERT_TRUE(owner_becomes(*a_node, 1));
  editor ea(a_node->port(), a_node->editor_token());
  editor eb(b_node->port(), b_node->editor_token());
  editor watcher(b_node->port(), b_node->viewer_token(), false);
  warm_up(ea);
  warm_up(eb);
  // The crowd: walkers on both nodes, turning and getting frames.
  constexpr int crowd_per_node = 5;
  std::vector<std::unique_ptr<editor>> crowd;
  for (int i = 0; i < crowd_per_node; ++i)
    for (auto* n : {a_node.get(), b_node.get()})
      crowd.push_back(std::make_unique<editor>(n->port(), n->viewer_token(), false, 320, 180));
  const auto period = 6s;
  std::vector<std::thread> threads;
  for (auto& c : crowd) threads.emplace_back([&c, period] { c->run(period + 1s, 100ms); });
  threads.emplace_back([&] { watcher.run(period + 1s, 100ms); });
  const std::size_t a_from = ea.acked.size(), b_from = eb.acked.size();
  threads.emplace_back([&] {
    eb.run(period, 100ms);
    eb.drain(1s);
  });
  ea.run(period, 20ms);
  ea.drain(1s);
  for (auto& t : threads) t.join();

  std::vector<double> lag;
  for (std::size_t i = a_from; i < ea.acked.size(); ++i) {
    auto it = watcher.applied_at.find(ea.acked[i].op_seq);
    if (it != watcher.applied_at.end()) lag.push_back(ms_between(ea.acked[i].at, it->second));
  }
  const auto round_trips = [](const editor& e, std::size_t from) {
    std::vector<double> out;
    for (std::size_t i = from; i < e.acked.size(); ++i)
      out.push_back(ms_between(e.sent_at.at(e.acked[i].seq), e.acked[i].at));
    return out;
  };
  std::vector<double> a_rtt = round_trips(ea, a_from), b_rtt = round_trips(eb, b_from);
  ASSERT_FALSE(lag.empty() || a_rtt.empty() || b_rtt.empty());
  for (auto* v : {&lag, &a_rtt, &b_rtt}) std::sort(v->begin(), v->end());
  // Nearest rank, of a sorted vector.
  const auto at = [](const std::vector<double>& v, double q) {
    return v[std::min(v.size() - 1, std::size_t(q * double(v.size())))];
  };
  std::size_t frames = watcher.frames.size();
  for (auto& c : crowd) frames += c->frames.size();
  std::printf(
      "replica lag over %zu ops (%d walkers per node, %zu frames to them): p50 %.2f ms, p99 %.2f ms, "
      "max %.2f ms (negative: the replica's client saw it first)\n",
      lag.size(), crowd_per_node, frames, at(lag, 0.5), at(lag, 0.99), lag.back());
  std::printf(
      "edit round trip: a client of the owner p50 %.2f ms p99 %.2f ms (%zu edits); "
      "of the replica p50 %.2f ms p99 %.2f ms (%zu edits)\n",
      at(a_rtt, 0.5), at(a_rtt, 0.99), a_rtt.size(), at(b_rtt, 0.5), at(b_rtt, 0.99), b_rtt.size());
}

}  // namespace
}  // namespace roomcast::server
