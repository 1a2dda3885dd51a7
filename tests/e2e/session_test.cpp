// Shared sessions over real WebSockets and HTTP on loopback: several
// sessions on one server, links and their regeneration, avatars, resuming
// and idempotent edits, and many editors converging on one level.

#include <gtest/gtest.h>

#include <random>
#include <thread>

#include <boost/json.hpp>

#include "level/level.hpp"
#include "level/level_files.hpp"
#include "level/level_writer.hpp"
#include "tests/e2e/peer.hpp"
#include "tests/e2e/scene_model.hpp"
#include "tests/e2e/server_test_support.hpp"

namespace roomcast::server {
namespace {

namespace json = boost::json;
using namespace std::chrono_literals;
using test::apply;
using test::http_call;
using test::peer;
using test::random_edit;
using test::test_server;
using test::text;
using test::tiny_site;

json::object parse_object(const std::string& body) {
  boost::system::error_code ec;
  json::value v = json::parse(body, ec);
  return !ec && v.is_object() ? v.as_object() : json::object{};
}

// The token in a link "/?session=...#token=...".
std::string token_of(const json::value& link) {
  const std::string s(link.as_string());
  return s.substr(s.find("token=") + 6);
}

TEST(Sessions, TheAdminMakesAndListsSessionsAndNobodyElseMay) {
  tiny_site site;
  test_server srv(site);
  const auto made =
      http_call(srv.port(), "POST", "/api/sessions", R"({"level":"default"})", srv.admin_token());
  ASSERT_EQ(made.status, 201) << made.body;
  const json::object m = parse_object(made.body);
  EXPECT_EQ(text(m, "session"), "default");  // the level's name: "lobby" is the first session's
  EXPECT_EQ(text(m, "level"), "tiny");
  // Absolute, for the address the request came to (its Host header).
  EXPECT_TRUE(text(m, "editor_link").starts_with("http://127.0.0.1/?session=default#token=")) << made.body;
  EXPECT_NE(token_of(m.at("editor_link")), token_of(m.at("viewer_link")));

  // The same level again gets a name of its own; a name asked for that is taken is refused.
  const auto again =
      http_call(srv.port(), "POST", "/api/sessions", R"({"level":"default"})", srv.admin_token());
  ASSERT_EQ(again.status, 201);
  EXPECT_EQ(text(parse_object(again.body), "session"), "default-2");
  EXPECT_EQ(http_call(srv.port(), "POST", "/api/sessions", R"({"level":"default","session":"lobby"})",
                      srv.admin_token())
                .status,
            409);

  const auto list = http_call(srv.port(), "GET", "/api/sessions", "", srv.admin_token());
  ASSERT_EQ(list.status, 200);
  const auto sessions = parse_object(list.body).at("sessions").as_array();
  ASSERT_EQ(sessions.size(), 3u);
  EXPECT_EQ(sessions[0].at("session"), "default");
  EXPECT_EQ(sessions[2].at("session"), "lobby");
  EXPECT_EQ(sessions[2].at("participants").to_number<int>(), 0);

  // Only the admin token: none or a wrong one is 401, a session's own token 403.
  EXPECT_EQ(http_call(srv.port(), "GET", "/api/sessions", "", "").status, 401);
  EXPECT_EQ(http_call(srv.port(), "GET", "/api/sessions", "", "nope").status, 401);
  EXPECT_EQ(http_call(srv.port(), "GET", "/api/sessions", "", srv.editor_token()).status, 403);
  EXPECT_EQ(
      http_call(srv.port(), "POST", "/api/sessions", R"({"level":"default"})", srv.viewer_token()).status,
      403);
  // Bad requests.
  const std::string admin = srv.admin_token();
  EXPECT_EQ(http_call(srv.port(), "POST", "/api/sessions", "{", admin).status, 400);
  EXPECT_EQ(http_call(srv.port(), "POST", "/api/sessions", R"({"level":7})", admin).status, 400);
  EXPECT_EQ(http_call(srv.port(), "POST", "/api/sessions", R"({"level":"nope"})", admin).status, 404);
  EXPECT_EQ(http_call(srv.port(), "POST", "/api/sessions", R"({"level":"../../etc/passwd"})", admin).status,
            400);
  EXPECT_EQ(
      http_call(srv.port(), "POST", "/api/sessions", R"({"level":"default","session":"a/b"})", admin).status,
      400);
  // A level whose model does not load is the asset's fault, as for uploads.
  site.dir.write("levels/broken.obj", "v 0 0 0\nf 1 2 3\n");
  site.dir.write("levels/shaky.json", R"({"format":"roomcast-level","version":1,"name":"shaky",
    "models":[{"id":"m1","asset":"broken.obj"}],"lights":[],"sprites":[],"ambient":0.3,
    "spawn":{"position":[0,0.5,3],"yaw":0,"pitch":0}})");
  const auto shaky = http_call(srv.port(), "POST", "/api/sessions", R"({"level":"shaky"})", admin);
  EXPECT_EQ(shaky.status, 422) << shaky.body;
  EXPECT_EQ(text(json::parse(shaky.body).at("error").as_object(), "code"), "asset_error") << shaky.body;
  EXPECT_NE(shaky.body.find("broken.obj"), std::string::npos) << shaky.body;
}

TEST(Sessions, AFullSessionRefusesTheNextJoinerAndServesTheOthers) {
  tiny_site site;
  test_server srv(site, [](server_options& o) { o.max_clients_per_session = 2; });
  peer a(srv.port()), b(srv.port()), c(srv.port());
  ASSERT_FALSE(a.join(srv.editor_token(), "Ann").empty());
  ASSERT_FALSE(b.join(srv.viewer_token(), "Bob").empty());
  EXPECT_TRUE(c.join(srv.viewer_token(), "Cy").empty());
  bool told = false;
  for (const json::object& o : c.skipped)
    if (text(o, "type") == "error") {
      told = true;
      EXPECT_EQ(text(o, "code"), "full");
      EXPECT_NE(text(o, "message").find("is full: 2 participants"), std::string::npos) << text(o, "message");
    }
  EXPECT_TRUE(told);
  EXPECT_EQ(c.wait_closed(), 1013);  // try again later
  // The two inside go on as before.
  a.edit(R"({"op":"set_ambient","ambient":0.7})", 1);
  EXPECT_TRUE(b.next("applied"));
  // A place that frees up can be taken.
  b.close();
  bool joined = false;
  for (int i = 0; i < 50 && !joined; ++i) {  // Bob's leave reaches the session soon after his close
    peer e(srv.port());
    joined = !e.join(srv.viewer_token(), "Di").empty();
    if (!joined) std::this_thread::sleep_for(20ms);
  }
  EXPECT_TRUE(joined);
}

TEST(Sessions, TheServerHoldsAtMostMaxSessions) {
  tiny_site site;
  test_server srv(site, [](server_options& o) { o.max_sessions = 2; });
  EXPECT_EQ(
      http_call(srv.port(), "POST", "/api/sessions", R"({"level":"default"})", srv.admin_token()).status,
      201);
  const auto over =
      http_call(srv.port(), "POST", "/api/sessions", R"({"level":"default"})", srv.admin_token());
  EXPECT_EQ(over.status, 409);
  EXPECT_EQ(text(parse_object(over.body).at("error").as_object(), "code"), "full");
  EXPECT_NE(over.body.find("--max-sessions"), std::string::npos) << over.body;
}

TEST(Sessions, TwoSessionsOnOneServerNeverCross) {
  tiny_site site;
  test_server srv(site);
  const auto made = http_call(srv.port(), "POST", "/api/sessions", R"({"level":"default","session":"other"})",
                              srv.admin_token());
  ASSERT_EQ(made.status, 201) << made.body;
  const json::object links = parse_object(made.body);
  const std::string other_editor = token_of(links.at("editor_link"));

  peer a(srv.port()), b(srv.port());
  a.join(srv.editor_token(), "Ann");
  ASSERT_FALSE(b.join(other_editor, "Bob", "other").empty());
  // A token of one session means nothing in the other.
  peer wrong(srv.port());
  EXPECT_TRUE(wrong.join(other_editor, "Eve", "lobby").empty());
  EXPECT_EQ(wrong.wait_closed(), 1008);

  const auto b_frame = b.settled_frame();
  a.edit(R"({"op":"set_ambient","ambient":1})", 1);
  ASSERT_TRUE(a.next("applied"));
  a.send(json::object{{"type", "set_camera"}, {"position", json::array{0.5, 0.5, 2}}});
  a.send(json::object{{"type", "select"}, {"id", "m1"}});
  b.edit(R"({"op":"add_light","position":[0,1,1]})", 1);
  auto bs = b.next("applied");
  ASSERT_TRUE(bs);
  EXPECT_EQ(bs->at("op_seq").to_number<int>(), 1);  // numbered in its own session
  EXPECT_EQ(text(bs->at("op").as_object(), "id"), "l2");

  a.settled_frame();
  b.settled_frame();
  EXPECT_FALSE(b.skipped_a("error"));
  for (const json::object& o : b.skipped) {
    EXPECT_NE(text(o, "type"), "applied") << json::serialize(o);
    if (text(o, "type") == "presence") {
      EXPECT_EQ(o.at("participants").as_array().size(), 1u);
    }
  }
  for (const json::object& o : a.skipped)
    if (text(o, "type") == "presence") {
      EXPECT_EQ(o.at("participants").as_array().size(), 1u);
    }
  peer c(srv.port());
  c.join(srv.viewer_token(), "Cy");
  EXPECT_EQ(c.welcome.at("scene").at("ambient").to_number<double>(), 1);
  EXPECT_EQ(c.welcome.at("scene").at("lights").as_array().size(), 1u);
}

TEST(Sessions, AnotherParticipantShowsAsAnAvatarInTheirColour) {
  tiny_site site;
  test_server srv(site);
  peer a(srv.port()), b(srv.port());
  a.join(srv.editor_token(), "Ann");
  b.join(srv.viewer_token(), "Bob");  // the second colour of the palette, #3cb44b: green
  a.send(json::object{{"type", "set_camera"}, {"position", json::array{0, 0.5, 4}}});
  b.send(json::object{{"type", "set_camera"}, {"position", json::array{0, 0.5, 9}}});  // behind Ann
  const auto before = a.settled_frame();
  ASSERT_TRUE(before);
  // Bob stands between Ann and the cube.
  b.send(json::object{{"type", "set_camera"}, {"position", json::array{0, 0.8, 2.5}}, {"yaw", 0}});
  const auto after = a.settled_frame();
  ASSERT_TRUE(after);
  const auto greenness = [](const render::image& img) {
    double sum = 0;
    for (std::size_t i = 0; i < img.rgba.size(); i += 4) sum += double(img.rgba[i + 1]) - double(img.rgba[i]);
    return sum / double(img.pixel_count());
  };
  EXPECT_GT(greenness(*after), greenness(*before) + 3) << greenness(*before) << " -> " << greenness(*after);
  // Bob does not see himself.
  const auto own = b.settled_frame();
  ASSERT_TRUE(own);
  EXPECT_LT(greenness(*own), greenness(*after) - 3);
}

TEST(Sessions, AnEditorRegeneratesTheViewerLinkAndItsHoldersAreLetGo) {
  tiny_site site;
  test_server srv(site);
  peer ed(srv.port()), other_ed(srv.port()), viewer(srv.port());
  ed.join(srv.editor_token(), "Ann");
  other_ed.join(srv.editor_token(), "Bob");
  const std::string old_viewer = srv.viewer_token();
  viewer.join(old_viewer, "Vi");
  ASSERT_TRUE(ed.welcome.contains("links"));
  EXPECT_FALSE(viewer.welcome.contains("links"));
  EXPECT_EQ(token_of(ed.welcome.at("links").at("viewer")), old_viewer);

  // Viewers cannot.
  viewer.send(json::object{{"type", "regenerate_link"}, {"seq", 1}, {"role", "editor"}});
  auto refused = viewer.next("error");
  ASSERT_TRUE(refused);
  EXPECT_EQ(text(*refused, "code"), "forbidden");

  ed.send(json::object{{"type", "regenerate_link"}, {"seq", 4}, {"role", "viewer"}});
  auto links = ed.next("links");
  ASSERT_TRUE(links);
  EXPECT_EQ(links->at("re").to_number<int>(), 4);
  const std::string new_viewer = token_of(links->at("viewer"));
  EXPECT_NE(new_viewer, old_viewer);
  EXPECT_EQ(token_of(links->at("editor")), srv.editor_token());
  auto theirs = other_ed.next("links");
  ASSERT_TRUE(theirs);
  EXPECT_EQ(token_of(theirs->at("viewer")), new_viewer);

  auto told = viewer.next("error");
  ASSERT_TRUE(told);
  EXPECT_EQ(text(*told, "code"), "unauthorized");
  EXPECT_NE(text(*told, "message").find("regenerated"), std::string::npos) << text(*told, "message");
  EXPECT_EQ(viewer.wait_closed(), 1008);

  peer stale(srv.port()), fresh(srv.port());
  EXPECT_TRUE(stale.join(old_viewer, "Old").empty());
  EXPECT_EQ(text(fresh.join(new_viewer, "New").empty() ? json::object{} : fresh.welcome, "role"), "viewer");
  // The editors are still there.
  ed.edit(R"({"op":"set_ambient","ambient":0.5})", 5);
  EXPECT_TRUE(other_ed.next("applied"));
}

TEST(Sessions, AReconnectWithTheResumeTokenIsTheSameParticipant) {
  tiny_site site;
  test_server srv(site);
  std::string id, resume;
  {
    peer a(srv.port());
    id = a.join(srv.editor_token(), "Ann");
    resume = text(a.welcome, "resume");
    ASSERT_EQ(resume.size(), 32u);
    EXPECT_EQ(a.welcome.at("resumed"), false);
    a.send(json::object{{"type", "set_camera"}, {"position", json::array{1, 1.2, 2}}, {"yaw", 30}});
    a.send(json::object{{"type", "select"}, {"id", "m1"}});
    a.edit(R"({"op":"update_model","id":"m1","position":[0.5,0,0]})", 7);
    ASSERT_TRUE(a.next("applied"));
    a.settled_frame();
    a.close();
  }
  peer watcher(srv.port());
  watcher.join(srv.viewer_token(), "Wa");

  peer back(srv.port());
  EXPECT_EQ(back.join(srv.editor_token(), "", "lobby", resume), id);
  EXPECT_EQ(back.welcome.at("resumed"), true);
  EXPECT_EQ(back.welcome.at("camera").at("position"), (json::array{1, 1.2, 2}));
  EXPECT_EQ(back.welcome.at("camera").at("yaw").to_number<double>(), 30);
  bool found = false;
  for (const json::value& p : back.welcome.at("participants").as_array())
    if (p.at("id") == json::value(id)) {
      found = true;
      EXPECT_EQ(p.at("name"), "Ann");
      EXPECT_EQ(p.at("selection"), "m1");
    }
  EXPECT_TRUE(found);
  // Who changed what, for the inspector.
  EXPECT_EQ(back.welcome.at("changes").at("m1").at("name"), "Ann");
  EXPECT_EQ(back.welcome.at("changes").at("m1").at("verb"), "moved");

  // The edit sent before the drop, retried: not applied twice.
  back.edit(R"({"op":"update_model","id":"m1","position":[0.5,0,0]})", 7);
  auto dup = back.next("error");
  ASSERT_TRUE(dup);
  EXPECT_EQ(text(*dup, "code"), "duplicate");
  EXPECT_EQ(dup->at("re").to_number<int>(), 7);
  // Its undo history came along.
  back.edit(R"({"op":"undo"})", 8);
  auto undo = back.next("applied");
  ASSERT_TRUE(undo);
  EXPECT_EQ(undo->at("op").at("position"), (json::array{0, 0, 0}));
  EXPECT_EQ(undo->at("op_seq").to_number<int>(), 2);

  // A token nobody holds is a fresh join, not an error.
  peer stranger(srv.port());
  const std::string sid = stranger.join(srv.editor_token(), "St", "lobby", std::string(32, 'a'));
  EXPECT_NE(sid, id);
  EXPECT_EQ(stranger.welcome.at("resumed"), false);
}

TEST(Sessions, FiveEditorsEditingAtRandomEndWithTheSavedLevel) {
  tiny_site site;
  test_server srv(site);
  constexpr std::size_t n = 5;
  std::vector<std::unique_ptr<peer>> peers;
  std::vector<json::object> scenes;
  std::vector<std::string> ids;
  for (std::size_t i = 0; i < n; ++i) {
    peers.push_back(std::make_unique<peer>(srv.port()));
    ids.push_back(peers.back()->join(srv.editor_token(), "E" + std::to_string(i)));
    ASSERT_FALSE(ids.back().empty());
    scenes.push_back(peers.back()->welcome.at("scene").as_object());
  }
  std::mt19937 rng(20261215);
  std::vector<int> seqs(n, 0), last_op(n, 0);
  int applied = 0, refused = 0;
  // Reads client i's messages until the answer to its seq; applies every
  // op on the way, checking they come in op_seq order without gaps.
  const auto read_until_answered = [&](std::size_t i) {
    for (;;) {
      auto m = peers[i]->next_text();
      if (!m) return false;
      const std::string type = text(*m, "type");
      const bool mine = m->contains("re") && m->at("re").to_number<int>() == seqs[i];
      if (type == "applied") {
        const int op_seq = m->at("op_seq").to_number<int>();
        EXPECT_EQ(op_seq, last_op[i] + 1) << "client " << i;
        last_op[i] = op_seq;
        apply(scenes[i], m->at("op").as_object());
        if (mine && text(*m, "by") == ids[i]) return true;
      } else if (type == "error") {
        EXPECT_TRUE(mine) << json::serialize(*m);
        EXPECT_EQ(text(*m, "code"), "not_found") << json::serialize(*m);
        ++refused;
        return true;
      }
    }
  };
  // 200 edits a second per client at most: within the message rate limit.
  const auto end = std::chrono::steady_clock::now() + 10s;
  auto next_round = std::chrono::steady_clock::now();
  while (std::chrono::steady_clock::now() < end) {
    std::this_thread::sleep_until(next_round);
    next_round += 5ms;
    for (std::size_t i = 0; i < n; ++i) {
      json::object op = random_edit(rng, scenes[i]);
      op["type"] = "edit";
      op["seq"] = ++seqs[i];
      peers[i]->send(op);
    }
    for (std::size_t i = 0; i < n; ++i) ASSERT_TRUE(read_until_answered(i)) << "client " << i;
  }
  applied = last_op[0];
  peers[0]->send(json::object{{"type", "edit"}, {"seq", ++seqs[0]}, {"op", "save_level"}});
  for (std::size_t i = 0; i < n; ++i) {
    // Everything up to and with the save, which comes after every other op.
    for (;;) {
      auto m = peers[i]->next_text();
      ASSERT_TRUE(m) << "client " << i;
      if (text(*m, "type") != "applied") continue;
      last_op[i] = m->at("op_seq").to_number<int>();
      apply(scenes[i], m->at("op").as_object());
      if (text(m->at("op").as_object(), "op") == "save_level") break;
    }
    EXPECT_EQ(last_op[i], last_op[0]);
  }
  auto saved = level::read_level_file(site.levels() / "default.json", site.levels());
  ASSERT_TRUE(saved) << saved.message();
  const json::value want = level::scene_to_json(saved->level);
  for (std::size_t i = 0; i < n; ++i) EXPECT_EQ(json::value(scenes[i]), want) << "client " << i;
  EXPECT_GT(applied, 100);
  RecordProperty("ops_applied", applied);
  RecordProperty("ops_refused", refused);
}

}  // namespace
}  // namespace roomcast::server
