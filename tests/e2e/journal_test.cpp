// The session journal and snapshots (server/session_store), and recovery:
// across a clean restart, from a torn journal, after kill -9, and editing
// turned off when the disk refuses a write.

#include <gtest/gtest.h>

#include <atomic>
#include <fstream>
#include <random>
#include <sstream>
#include <thread>

#include <boost/json.hpp>

#include "level/exact_json.hpp"
#include "level/level.hpp"
#include "level/level_reader.hpp"
#include "level/session_store.hpp"
#include "tests/e2e/child_server.hpp"
#include "tests/e2e/peer.hpp"
#include "tests/e2e/scene_model.hpp"
#include "tests/e2e/server_test_support.hpp"

namespace roomcast::server {
namespace {

namespace fs = std::filesystem;
namespace json = boost::json;
using namespace std::chrono_literals;
using test::apply;
using test::child_server;
using test::peer;
using test::random_edit;
using test::temp_dir;
using test::test_server;
using test::text;
using test::tiny_site;

std::string read_text(const fs::path& file) {
  std::ifstream in(file, std::ios::binary);
  std::stringstream s;
  s << in.rdbuf();
  return s.str();
}

void write_text(const fs::path& file, const std::string& text) {
  std::ofstream(file, std::ios::binary | std::ios::trunc) << text;
}

level::level_doc small_level() {
  auto parsed =
      level::parse_level(R"({"name":"small","models":[{"id":"m1","asset":"cube.obj"}],"ambient":0.25})", "");
  EXPECT_TRUE(parsed) << parsed.message();
  return parsed->level;
}

level::journal_record record(std::uint64_t seq, double ambient) {
  return {seq, "c1", json::object{{"op", "set_ambient"}, {"ambient", ambient}}, std::nullopt, "", 0, ""};
}

// A folder with a snapshot at op 0 and records 1..n (ambient 0.1, 0.2, ...).
std::unique_ptr<level::session_store> folder_with_records(const fs::path& dir, int n) {
  auto store = level::session_store::open(dir);
  EXPECT_TRUE(store) << store.message();
  EXPECT_TRUE((*store)->write_meta("lobby", "e0", "v0"));
  EXPECT_TRUE((*store)->write_snapshot(0, std::string("default.json"), small_level()));
  for (int i = 1; i <= n; ++i) EXPECT_TRUE((*store)->append(record(std::uint64_t(i), i / 10.0)));
  return std::move(*store);
}

TEST(SessionStore, ReadsBackTheSnapshotAndEveryRecordInOrder) {
  temp_dir dir;
  auto store = folder_with_records(dir.path(), 3);
  EXPECT_EQ(store->records_since_snapshot(), 3u);
  auto read = level::read_session_folder(dir.path());
  ASSERT_TRUE(read) << read.message();
  EXPECT_EQ(read->name, "lobby");
  EXPECT_EQ(read->editor_token, "e0");
  EXPECT_EQ(read->viewer_token, "v0");
  EXPECT_EQ(read->level_file, "default.json");
  EXPECT_EQ(read->level, small_level());
  ASSERT_EQ(read->records.size(), 3u);
  for (std::size_t i = 0; i < 3; ++i) {
    EXPECT_EQ(read->records[i].op_seq, i + 1);
    EXPECT_EQ(read->records[i].op.at("ambient").as_double(), double(i + 1) / 10.0);
  }
  EXPECT_TRUE(read->warnings.empty());
  // session.json holds tokens: only the server's user may read it.
  EXPECT_EQ(fs::status(dir.path() / "session.json").permissions() & fs::perms::others_read, fs::perms::none);
}

TEST(SessionStore, ATornLastRecordIsDroppedNeverAppliedInPart) {
  temp_dir dir;
  folder_with_records(dir.path(), 3).reset();
  const std::string whole = read_text(dir.path() / "journal");
  const std::size_t third = whole.rfind('\n', whole.size() - 2) + 1;
  // Cut anywhere inside the last record: one byte of it, half, all but its newline.
  for (const std::size_t cut : {third + 1, third + (whole.size() - third) / 2, whole.size() - 1}) {
    write_text(dir.path() / "journal", whole.substr(0, cut));
    auto read = level::read_session_folder(dir.path());
    ASSERT_TRUE(read) << read.message();
    EXPECT_EQ(read->records.size(), 2u) << "cut at " << cut;
    ASSERT_EQ(read->warnings.size(), 1u);
    EXPECT_NE(read->warnings[0].find("cut short"), std::string::npos) << read->warnings[0];
  }
}

TEST(SessionStore, ADamagedRecordStopsTheReplayThere) {
  temp_dir dir;
  folder_with_records(dir.path(), 3).reset();
  std::string journal = read_text(dir.path() / "journal");
  const std::size_t second = journal.find('\n') + 1;
  const std::size_t op = journal.find("set_ambient", second);
  ASSERT_NE(op, std::string::npos);
  journal[op] = 'S';  // still JSON, still an op name: only the checksum tells
  write_text(dir.path() / "journal", journal);
  auto read = level::read_session_folder(dir.path());
  ASSERT_TRUE(read) << read.message();
  EXPECT_EQ(read->records.size(), 1u);
  ASSERT_EQ(read->warnings.size(), 1u);
  EXPECT_NE(read->warnings[0].find("checksum"), std::string::npos) << read->warnings[0];
}

TEST(SessionStore, RecordsTheSnapshotHoldsAreSkipped) {
  // A crash after a snapshot was renamed into place but before the journal
  // was emptied leaves records the snapshot already holds.
  temp_dir dir;
  auto store = folder_with_records(dir.path(), 4);
  const std::string journal = read_text(dir.path() / "journal");
  ASSERT_TRUE(store->write_snapshot(2, std::nullopt, small_level()));
  write_text(dir.path() / "journal", journal);
  auto read = level::read_session_folder(dir.path());
  ASSERT_TRUE(read) << read.message();
  EXPECT_EQ(read->op_seq, 2u);
  EXPECT_FALSE(read->level_file);
  ASSERT_EQ(read->records.size(), 2u);
  EXPECT_EQ(read->records[0].op_seq, 3u);
  EXPECT_EQ(read->records[1].op_seq, 4u);
}

TEST(SessionStore, AMissingOrBrokenSnapshotIsAnError) {
  temp_dir dir;
  folder_with_records(dir.path(), 1).reset();
  write_text(dir.path() / "snapshot.json", "{\"op_seq\":0}\n{\"models\":[{\"asset\":7}]}");
  auto broken = level::read_session_folder(dir.path());
  ASSERT_FALSE(broken);
  EXPECT_NE(broken.message().find("snapshot.json"), std::string::npos) << broken.message();
  fs::remove(dir.path() / "snapshot.json");
  EXPECT_FALSE(level::read_session_folder(dir.path()));
}

// Edits of every kind in one client's session; the scene it holds after each.
struct edit_run {
  json::object scene;
  std::vector<json::object> after;  // after[k]: the scene after op k + 1
  int op_seq = 0;
};

void run_edits(peer& p, edit_run& run, const std::vector<std::string>& ops) {
  int seq = 100;
  for (const std::string& op : ops) {
    p.edit(op, ++seq);
    auto m = p.next("applied");
    ASSERT_TRUE(m) << op;
    run.op_seq = m->at("op_seq").to_number<int>();
    apply(run.scene, m->at("op").as_object());
    run.after.push_back(run.scene);
  }
}

const std::vector<std::string> every_kind = {
    R"({"op":"add_model","asset":"cube.obj","position":[1.25,0,-0.5],"scale":0.3})",
    R"({"op":"update_light","id":"l1","power":7.75})",
    R"({"op":"set_sun","direction":[0.3,-1,0.2],"power":0.6})",
    R"({"op":"add_light","position":[0.1,2,0.3],"power":1.1})",
    R"({"op":"remove_model","id":"m1"})",
    R"({"op":"set_ambient","ambient":0.123456789012345})",
    R"({"op":"undo"})",
    R"({"op":"add_sprite","texture":"dot.png","position":[0,0,-1],"size":[0.5,0.5]})",
    R"({"op":"update_sprite","id":"s2","target":[1,0,-1],"speed":0.5})",
};

TEST(Recovery, EditsAndLinksSurviveARestart) {
  tiny_site site(true);
  temp_dir state;
  edit_run run;
  std::string editor, viewer;
  {
    // Snapshots every 3 ops: the restart reads a snapshot and a journal tail.
    test_server a(site, [&](server_options& o) {
      o.state_dir = state.path();
      o.snapshot_every = 3;
    });
    peer p(a.port());
    ASSERT_FALSE(p.join(a.editor_token(), "Ann").empty());
    run.scene = p.welcome.at("scene").as_object();
    run_edits(p, run, every_kind);
    editor = a.editor_token();
    viewer = a.viewer_token();
  }
  test_server b(site, [&](server_options& o) { o.state_dir = state.path(); });
  EXPECT_EQ(b.editor_token(), editor);
  EXPECT_EQ(b.viewer_token(), viewer);
  peer q(b.port());
  ASSERT_FALSE(q.join(editor, "Ann").empty());
  EXPECT_EQ(q.welcome.at("scene"), json::value(run.scene));
  EXPECT_EQ(q.welcome.at("op_seq").to_number<int>(), run.op_seq);
  // Numbering goes on, and no id handed out before (m1 was removed) is
  // handed out again.
  q.edit(R"({"op":"add_model","asset":"cube.obj"})", 1);
  auto added = q.next("applied");
  ASSERT_TRUE(added);
  EXPECT_EQ(added->at("op_seq").to_number<int>(), run.op_seq + 1);
  EXPECT_EQ(text(added->at("op").as_object(), "id"), "m3");
}

TEST(Recovery, ATornJournalRecoversToTheLastWholeOp) {
  tiny_site site(true);
  temp_dir state, copy;
  edit_run run;
  {
    test_server a(site, [&](server_options& o) { o.state_dir = state.path(); });
    peer p(a.port());
    ASSERT_FALSE(p.join(a.editor_token(), "Ann").empty());
    run.scene = p.welcome.at("scene").as_object();
    run_edits(p, run, every_kind);
    // What the disk holds while the server runs is what a crash would leave.
    fs::copy(state.path(), copy.path(), fs::copy_options::recursive | fs::copy_options::overwrite_existing);
  }
  const fs::path journal = copy.path() / "lobby" / "journal";
  std::string bytes = read_text(journal);
  ASSERT_EQ(std::count(bytes.begin(), bytes.end(), '\n'), std::ptrdiff_t(every_kind.size()));
  bytes.resize(bytes.size() - 7);
  write_text(journal, bytes);

  const auto last_whole = json::value(run.after[every_kind.size() - 2]);
  {
    test_server b(site, [&](server_options& o) { o.state_dir = copy.path(); });
    peer q(b.port());
    ASSERT_FALSE(q.join(b.editor_token(), "Ann").empty());
    EXPECT_EQ(q.welcome.at("scene"), last_whole);
    EXPECT_EQ(q.welcome.at("op_seq").to_number<int>(), run.op_seq - 1);
    // The session goes on from there, and its journal is whole again.
    q.edit(R"({"op":"set_ambient","ambient":0.5})", 1);
    ASSERT_TRUE(q.next("applied"));
    fs::copy(copy.path(), state.path(), fs::copy_options::recursive | fs::copy_options::overwrite_existing);
  }
  test_server c(site, [&](server_options& o) { o.state_dir = state.path(); });
  peer r(c.port());
  ASSERT_FALSE(r.join(c.editor_token(), "Ann").empty());
  json::object want = last_whole.as_object();
  want["ambient"] = 0.5;
  EXPECT_EQ(r.welcome.at("scene"), json::value(want));
}

// The records of a journal file, by op number (a torn last line is left out).
std::map<int, json::object> journal_ops(const fs::path& file) {
  std::map<int, json::object> out;
  std::istringstream in(read_text(file));
  std::string line;
  while (std::getline(in, line)) {
    if (in.eof() || line.size() < 10) break;  // no newline after it: torn
    auto v = level::parse_json_exact(std::string_view(line).substr(9));
    if (!v) break;
    out[v->at("op_seq").to_number<int>()] = v->at("op").as_object();
  }
  return out;
}

TEST(Recovery, KillNineWhileFiveEditorsEditLosesNoAppliedOp) {
  tiny_site site;
  temp_dir state;
  std::optional<child_server> srv;
  srv.emplace(child_server::options{
      site.levels(), state.path() / "state", {"--snapshot-every", "100000000", "--log-level", "warn"}, {}});
  constexpr std::size_t n = 5;
  std::vector<std::unique_ptr<peer>> peers;
  std::vector<json::object> scenes;
  for (std::size_t i = 0; i < n; ++i) {
    peers.push_back(std::make_unique<peer>(srv->port()));
    ASSERT_FALSE(peers.back()->join(srv->editor_token(), "E" + std::to_string(i)).empty());
    scenes.push_back(peers.back()->welcome.at("scene").as_object());
  }
  const json::object start_scene = scenes[0];
  // Every applied op any client saw, by number; each client's must agree.
  std::map<int, json::object> seen;
  std::vector<int> last_op(n, 0);
  std::mt19937 rng(20261215);
  std::atomic<bool> killed{false};
  const auto kill_after = std::chrono::milliseconds(1500 + rng() % 1500);
  std::thread killer([&] {
    std::this_thread::sleep_for(kill_after);
    srv->kill();
    killed = true;
  });
  // Each client sends an edit (now and then an undo or redo), then reads
  // until it is answered; until the server is gone.
  std::vector<int> seqs(n, 0);
  bool alive = true;
  while (alive) {
    for (std::size_t i = 0; i < n && alive; ++i) {
      json::object op = random_edit(rng, scenes[i]);
      if (rng() % 10 == 0) op = {{"op", rng() % 2 ? "undo" : "redo"}};
      op["type"] = "edit";
      op["seq"] = ++seqs[i];
      peers[i]->send(op);
    }
    for (std::size_t i = 0; i < n && alive; ++i) {
      for (;;) {
        auto m = peers[i]->next_text(killed ? 2s : test::long_wait);
        if (!m) {
          alive = false;
          break;
        }
        const std::string type = text(*m, "type");
        const bool mine = m->contains("re") && m->at("re").to_number<int>() == seqs[i];
        if (type == "applied") {
          const int op_seq = m->at("op_seq").to_number<int>();
          EXPECT_EQ(op_seq, last_op[i] + 1);
          last_op[i] = op_seq;
          const json::object& op = m->at("op").as_object();
          apply(scenes[i], op);
          if (auto [it, fresh] = seen.emplace(op_seq, op); !fresh) {
            EXPECT_EQ(it->second, op);
          }
          if (mine) break;
        } else if (type == "error") {
          if (mine) break;
        }
      }
    }
  }
  killer.join();
  ASSERT_TRUE(killed);
  const int m = seen.empty() ? 0 : seen.rbegin()->first;
  ASSERT_GT(m, 50) << "too few ops before the kill to mean anything";

  // The journal holds every op anyone saw, as they saw it, and perhaps a
  // few more that were written but not yet announced.
  const auto journal = journal_ops(state.path() / "state" / "lobby" / "journal");
  for (const auto& [seq, op] : seen) {
    const auto it = journal.find(seq);
    ASSERT_NE(it, journal.end()) << "op " << seq << " was applied but is not in the journal";
    EXPECT_EQ(it->second, op) << "op " << seq;
  }
  json::object want = start_scene;
  for (const auto& [seq, op] : journal) apply(want, op);
  const int k = journal.empty() ? 0 : journal.rbegin()->first;
  RecordProperty("ops_seen", m);
  RecordProperty("ops_journaled", k);

  const std::string token = srv->editor_token();
  peers.clear();
  srv.emplace(child_server::options{site.levels(), state.path() / "state", {"--log-level", "warn"}, {}});
  // The old link still works: the tokens came back too.
  EXPECT_EQ(srv->editor_token(), token);
  peer after(srv->port());
  ASSERT_FALSE(after.join(token, "After").empty()) << srv->log();
  EXPECT_EQ(after.welcome.at("op_seq").to_number<int>(), k);
  EXPECT_EQ(after.welcome.at("scene"), json::value(want));
}

TEST(Recovery, AFailingWriteTurnsEditingOffAndKeepsWhatWasSaved) {
  tiny_site site;
  temp_dir state;
  std::optional<child_server> srv;
  // Every file the server writes is cut off at 8 KiB: the journal reaches
  // it after some tens of edits.
  srv.emplace(child_server::options{site.levels(), state.path() / "state", {"--log-level", "warn"}, 8192});
  peer ann(srv->port()), bob(srv->port()), viewer(srv->port());
  ASSERT_FALSE(ann.join(srv->editor_token(), "Ann").empty());
  ASSERT_FALSE(bob.join(srv->editor_token(), "Bob").empty());
  ASSERT_FALSE(viewer.join(srv->viewer_token(), "Vi").empty());
  json::object scene = ann.welcome.at("scene").as_object();
  ann.edit(R"({"op":"save_level"})", 1);
  ASSERT_TRUE(ann.next("applied"));
  const std::string saved = read_text(site.levels() / "default.json");

  std::optional<json::object> refusal;
  for (int seq = 2; seq < 400 && !refusal; ++seq) {
    ann.edit(R"({"op":"update_light","id":"l1","power":)" + std::to_string(seq % 9 + 0.5) +
                 R"(,"position":[1,3,3]})",
             seq);
    for (;;) {
      auto m = ann.next_text();
      ASSERT_TRUE(m) << srv->log();
      if (text(*m, "type") == "applied") {
        apply(scene, m->at("op").as_object());
        break;
      }
      if (text(*m, "type") == "error") {
        refusal = *m;
        break;
      }
    }
  }
  ASSERT_TRUE(refusal) << "no write failed";
  EXPECT_EQ(text(*refusal, "code"), "read_only");
  EXPECT_NE(text(*refusal, "message").find("File too large"), std::string::npos) << text(*refusal, "message");
  // Every editor is told, and later edits are refused the same way.
  auto told = bob.next("error");
  ASSERT_TRUE(told);
  EXPECT_EQ(text(*told, "code"), "read_only");
  bob.edit(R"({"op":"set_ambient","ambient":0.9})", 1);
  auto later = bob.next("error");
  ASSERT_TRUE(later);
  EXPECT_EQ(text(*later, "code"), "read_only");
  // Viewers go on being served.
  viewer.settled_frame(300ms);
  viewer.send(json::object{{"type", "key"}, {"code", "KeyW"}, {"down", true}});
  EXPECT_GT(viewer.frames_within(1s), 0);
  // The level file saved before is untouched.
  EXPECT_EQ(read_text(site.levels() / "default.json"), saved);

  // A restart without the limit brings back every edit that was applied.
  srv->stop();
  srv.emplace(child_server::options{site.levels(), state.path() / "state", {"--log-level", "warn"}, {}});
  peer again(srv->port());
  ASSERT_FALSE(again.join(srv->editor_token(), "Ann").empty()) << srv->log();
  EXPECT_EQ(again.welcome.at("scene"), json::value(scene));
  EXPECT_FALSE(again.welcome.contains("read_only"));
  again.edit(R"({"op":"set_ambient","ambient":0.9})", 1);
  EXPECT_TRUE(again.next("applied"));
}

}  // namespace
}  // namespace roomcast::server
