// What a power cut leaves of a session's files (tests/session/crash_states.hpp):
// a run of real edits through the session's persistence (journal records by
// group commit, snapshots, saves of the level file) is recorded by the file
// layer's test mode; at every point of it, each state a cut could leave is
// recovered with the real recovery code (read_session_folder, replay), and
// must hold every op acknowledged before that point, read whole.
//
// ROOMCAST_CRASH_OPS (default 24) sets the run's ops and ROOMCAST_CRASH_RANDOM
// (default 2) the random mixes tried at each point besides the systematic
// states; the test prints how many states it tried.
#include <gtest/gtest.h>

#include <cstdlib>
#include <fstream>
#include <iostream>
#include <iterator>
#include <mutex>
#include <random>

#include <boost/json.hpp>

#include "common/file_trace.hpp"
#include "level/asset_store.hpp"
#include "level/edit_ops.hpp"
#include "level/level_files.hpp"
#include "level/level_reader.hpp"
#include "level/level_writer.hpp"
#include "level/session_store.hpp"
#include "server/session/session_persistence.hpp"
#include "tests/session/crash_states.hpp"
#include "tests/test_support.hpp"

namespace roomcast::server {
namespace {

namespace fs = std::filesystem;
namespace json = boost::json;
using roomcast::test::crash_model;
using roomcast::test::temp_dir;

std::size_t env_count(const char* name, std::size_t fallback) {
  const char* v = std::getenv(name);
  return v && *v ? std::size_t(std::strtoull(v, nullptr, 10)) : fallback;
}

// The i-th edit of the run: lights added and changed, the ambient set.
json::object edit_of(std::size_t i, const level::level_doc& level) {
  const double x = double(i % 7) * 0.25;
  if (level.lights.empty() || i % 4 == 0)
    return json::object{{"op", "add_light"}, {"position", json::array{x, 2.0, -x}}, {"power", 1.5 + x}};
  if (i % 4 == 1) return json::object{{"op", "set_ambient"}, {"ambient", 0.05 * double(i % 10)}};
  return json::object{
      {"op", "update_light"}, {"id", level.lights[i % level.lights.size()].id}, {"power", 0.125 * double(i)}};
}

// One recorded run: every file event, the op each flush made durable (at
// the event it came after), the level after each op, and each save.
struct recorded_run {
  std::vector<common::file_event> events;
  std::vector<std::pair<std::size_t, std::uint64_t>> acks;   // (events before it, durable op)
  std::vector<level::level_doc> levels;                      // [op] the level after it
  std::vector<std::pair<std::uint64_t, std::string>> saves;  // (op, the level file's text)
};

class CrashStates : public ::testing::Test {
 protected:
  fs::path state() const { return dir_.path() / "state" / "lobby"; }
  fs::path levels() const { return dir_.path() / "levels"; }

  // The session's life as the server leads it (open_store, then the edit
  // pipeline): its folder made with a snapshot at op 0 and session.json, then ops handed to the flusher (some
  // waited for, some in flight together), a snapshot every 5 records, a save every 9 ops. The level file
  // written before is on the disk whole: `model` starts so.
  recorded_run run(std::size_t ops, crash_model& model) {
    recorded_run r;
    fs::create_directories(levels());
    level::level_doc level;
    level.name = "lab";
    EXPECT_TRUE(level::write_level_file(levels() / "lab.json", level));
    model.add_existing(levels() / "lab.json");
    r.levels.push_back(level);
    std::mutex m;
    common::file_recorder recorder = [&](const common::file_event& e) {
      std::lock_guard lock(m);
      r.events.push_back(e);
    };
    common::set_file_recorder(&recorder);
    auto store = level::session_store::open(state());
    EXPECT_TRUE(store) << store.message();
    EXPECT_TRUE((*store)->write_snapshot(0, std::string("lab.json"), level));
    EXPECT_TRUE((*store)->write_meta("lobby", "e", "v"));
    session_persistence p("lobby", levels(), [](const std::string& why) { ADD_FAILURE() << why; });
    p.attach(std::move(*store), 5, "", 0, [&](std::uint64_t durable, const std::string& error) {
      EXPECT_EQ(error, "");
      std::lock_guard lock(m);
      r.acks.push_back({r.events.size(), durable});
    });
    level::asset_store assets(levels());
    level::id_counters ids;
    ids.observe(level);
    for (std::size_t i = 1; i <= ops; ++i) {
      json::object op;
      if (i % 9 == 0) {
        EXPECT_TRUE(level::write_level_file(levels() / "lab.json", level));
        r.saves.push_back({i, level::serialize_level(level)});
        op = json::object{{"op", "save_level"}, {"level", "lab"}, {"file", "lab.json"}, {"name", "lab"}};
      } else {
        auto e = level::apply_edit(level, edit_of(i, level), ids, {assets, levels()});
        auto& a = std::get<level::applied_edit>(e);
        level = std::move(a.level);
        op = a.op;
      }
      r.levels.push_back(level);
      level::journal_record record;
      record.op_seq = i;
      record.by = "c1";
      record.op = op;
      EXPECT_TRUE(p.append(std::move(record)));
      p.after_op(i, level, levels() / "lab.json");
      if (i % 3 == 0) p.drain();  // the others go on in flight together
    }
    p.at_stop(ops, level, levels() / "lab.json");
    common::set_file_recorder(nullptr);
    return r;
  }

  // A state's files, under a fresh folder: what the server would find.
  static fs::path lay_out(const crash_model::disk& d, const fs::path& from, const fs::path& to) {
    fs::remove_all(to);
    for (const auto& [path, bytes] : d) {
      const fs::path target = to / fs::path(path).lexically_relative(from);
      fs::create_directories(target.parent_path());
      std::ofstream(target, std::ios::binary) << bytes;
    }
    return to;
  }

  // Recovers one state; an empty string when it holds every op up to
  // `acked` read whole, else what is wrong.
  std::string check(const crash_model::disk& d, const recorded_run& r, std::uint64_t acked,
                    std::uint64_t saved_acked) {
    const fs::path root = lay_out(d, dir_.path(), dir_.path() / "recovered");
    const fs::path folder = root / "state" / "lobby";
    if (!fs::exists(folder / "session.json") && acked == 0 && saved_acked == 0) return {};
    auto stored = level::read_session_folder(folder);
    if (!stored) return "refused: " + stored.message();
    level::asset_store assets(root / "levels");
    level::id_counters ids;
    auto out = level::replay(std::move(*stored), ids, {assets, root / "levels"});
    for (const std::string& w : out.warnings)
      if (w.find("the last record") == std::string::npos) return "warning: " + w;
    if (out.op_seq < acked)
      return "op " + std::to_string(acked) + " was acked, recovered up to " + std::to_string(out.op_seq);
    if (out.op_seq >= r.levels.size() || !(out.level == r.levels[out.op_seq]))
      return "the level recovered at op " + std::to_string(out.op_seq) + " is not the level of that op";
    std::string text;
    std::ifstream in(root / "levels" / "lab.json", std::ios::binary);
    text.assign(std::istreambuf_iterator<char>(in), {});
    if (auto parsed = level::parse_level(text, "lab.json"); !parsed)
      return "the level file is not whole: " + parsed.message();
    if (saved_acked == 0) return {};
    for (const auto& [op, saved] : r.saves)
      if (op >= saved_acked && saved == text) return {};
    return "the level file saved at op " + std::to_string(saved_acked) + " is not there whole";
  }

  temp_dir dir_;
};

TEST_F(CrashStates, EveryAckedOpSurvivesEveryCutOfARun) {
  const std::size_t ops = env_count("ROOMCAST_CRASH_OPS", 24);
  const std::size_t random = env_count("ROOMCAST_CRASH_RANDOM", 2);
  crash_model model;
  recorded_run r = run(ops, model);
  ASSERT_FALSE(r.acks.empty());
  ASSERT_EQ(r.acks.back().second, ops);

  std::mt19937 rng(29);
  std::size_t states = 0, points = 0, failures = 0;
  std::uint64_t acked = 0, saved_acked = 0;
  std::size_t next_ack = 0;
  for (std::size_t k = 0; k <= r.events.size(); ++k) {
    // Acks that came after the first k events count at point k.
    while (next_ack < r.acks.size() && r.acks[next_ack].first <= k) acked = r.acks[next_ack++].second;
    for (const auto& [op, text] : r.saves)
      if (op <= acked) saved_acked = op;
    ++points;
    for (const crash_model::disk& d : model.states(random, rng)) {
      ++states;
      if (auto wrong = check(d, r, acked, saved_acked); !wrong.empty() && ++failures <= 5)
        ADD_FAILURE() << "a cut after " << k << " of " << r.events.size() << " file events: " << wrong;
    }
    if (k < r.events.size()) model.apply(r.events[k]);
  }
  std::cout << "crash states: " << ops << " ops, " << r.events.size() << " file events, " << points
            << " points, " << states << " states recovered, " << failures
            << " lost an acked op or were refused" << std::endl;
  EXPECT_EQ(failures, 0u);
}

}  // namespace
}  // namespace roomcast::server
