// How the server ends a connection (docs/sessions.md, "How a connection
// ends"): for each end, the error that comes before the close, the close code,
// and the close reason, which is the end code a client switches on.

#include <gtest/gtest.h>

#include <chrono>
#include <cstdint>
#include <string>
#include <thread>

#include <boost/json.hpp>

#include "tests/e2e/peer.hpp"
#include "tests/e2e/server_test_support.hpp"

namespace roomcast::server {
namespace {

namespace json = boost::json;
using test::peer;
using test::test_server;
using test::text;
using test::tiny_site;

// The error `p` was told last before the close (one it skipped, or the next), or an empty object.
json::object last_error(peer& p) {
  for (auto it = p.skipped.rbegin(); it != p.skipped.rend(); ++it)
    if (text(*it, "type") == "error") return *it;
  auto e = p.next("error");
  return e ? *e : json::object{};
}

// The server closed `p` with `close` and the end code `reason`.
void expect_closed(peer& p, std::uint16_t close, const std::string& reason) {
  EXPECT_EQ(p.wait_closed(), close);
  EXPECT_EQ(p.close_reason(), reason);
}

TEST(ConnectionEnd, AWrongTokenIsUnauthorized) {
  tiny_site site;
  test_server srv(site);
  peer p(srv.port());
  EXPECT_TRUE(p.join("not-the-token", "Eve").empty());
  EXPECT_EQ(text(last_error(p), "code"), "unauthorized");
  expect_closed(p, 1008, "unauthorized");
}

TEST(ConnectionEnd, AFullSessionIsFull) {
  tiny_site site;
  test_server srv(site, [](server_options& o) { o.max_clients_per_session = 1; });
  peer in(srv.port()), out(srv.port());
  ASSERT_FALSE(in.join(srv.editor_token(), "Ann").empty());
  EXPECT_TRUE(out.join(srv.editor_token(), "Bob").empty());
  EXPECT_EQ(text(last_error(out), "code"), "full");
  expect_closed(out, 1013, "full");
}

TEST(ConnectionEnd, ARegeneratedLinkIsLinkRegenerated) {
  tiny_site site;
  test_server srv(site);
  peer editor(srv.port()), viewer(srv.port());
  ASSERT_FALSE(editor.join(srv.editor_token(), "Ann").empty());
  ASSERT_FALSE(viewer.join(srv.viewer_token(), "Vic").empty());
  editor.send(json::object{{"type", "regenerate_link"}, {"seq", 1}, {"role", "viewer"}});
  EXPECT_EQ(text(last_error(viewer), "code"), "unauthorized");
  expect_closed(viewer, 1008, "link_regenerated");
}

TEST(ConnectionEnd, ARemovedParticipantIsRemovedAndCannotResume) {
  tiny_site site;
  test_server srv(site);
  peer editor(srv.port()), viewer(srv.port());
  ASSERT_FALSE(editor.join(srv.editor_token(), "Ann").empty());
  const std::string vic = viewer.join(srv.viewer_token(), "Vic");
  ASSERT_FALSE(vic.empty());
  const std::string resume = text(viewer.welcome, "resume");
  ASSERT_FALSE(resume.empty());
  editor.send(json::object{{"type", "remove_participant"}, {"seq", 1}, {"id", vic}});
  const auto removed = editor.next("removed");
  ASSERT_TRUE(removed);
  EXPECT_EQ(text(*removed, "id"), vic);
  EXPECT_EQ(removed->at("re"), 1);
  expect_closed(viewer, 1008, "removed");
  // Their resume secret is dead: the link joins again, as somebody new.
  peer back(srv.port());
  EXPECT_NE(back.join(srv.viewer_token(), "Vic", "lobby", resume), vic);
  EXPECT_EQ(back.welcome.at("resumed"), false);
}

TEST(ConnectionEnd, AResumeWhileTheOldConnectionIsOpenReplacesIt) {
  tiny_site site;
  test_server srv(site);
  peer old_link(srv.port()), watcher(srv.port());
  const std::string ann = old_link.join(srv.editor_token(), "Ann");
  ASSERT_FALSE(ann.empty());
  old_link.edit(R"({"op":"update_model","id":"m1","position":[0.5,0,0]})", 7);
  ASSERT_TRUE(old_link.next("applied"));
  ASSERT_FALSE(watcher.join(srv.viewer_token(), "Wa").empty());

  // The page lost its link and came back before the server saw the drop.
  peer back(srv.port());
  EXPECT_EQ(back.join(srv.editor_token(), "", "lobby", text(old_link.welcome, "resume")), ann);
  EXPECT_EQ(back.welcome.at("resumed"), true);
  EXPECT_EQ(back.welcome.at("participants").as_array().size(), 2u);  // Ann once, and the watcher
  expect_closed(old_link, 1008, "replaced");

  // The old connection's end, once the server has seen it, leaves Ann in
  // the session with her undo step (were she taken away, a newcomer's
  // welcome would not list her, and her undo would be refused).
  std::this_thread::sleep_for(std::chrono::milliseconds(300));
  peer later(srv.port());
  ASSERT_FALSE(later.join(srv.viewer_token(), "Lu").empty());
  bool listed = false;
  for (const json::value& p : later.welcome.at("participants").as_array())
    listed = listed || p.at("id") == json::value(ann);
  EXPECT_TRUE(listed);
  back.send(json::object{{"type", "edit"}, {"seq", 8}, {"op", "undo"}});
  const auto undone = back.next("applied");
  ASSERT_TRUE(undone);
  EXPECT_EQ(undone->at("re"), 8);
}

TEST(ConnectionEnd, OnlyAnEditorRemovesAndOnlySomeoneElse) {
  tiny_site site;
  test_server srv(site);
  peer editor(srv.port()), viewer(srv.port());
  const std::string ann = editor.join(srv.editor_token(), "Ann");
  ASSERT_FALSE(viewer.join(srv.viewer_token(), "Vic").empty());
  viewer.send(json::object{{"type", "remove_participant"}, {"seq", 1}, {"id", ann}});
  EXPECT_EQ(text(last_error(viewer), "code"), "forbidden");
  editor.send(json::object{{"type", "remove_participant"}, {"seq", 2}, {"id", ann}});
  EXPECT_EQ(text(last_error(editor), "code"), "invalid_argument");
  editor.send(json::object{{"type", "remove_participant"}, {"seq", 3}, {"id", "c999"}});
  EXPECT_EQ(text(last_error(editor), "code"), "not_found");
  // Nobody was removed: both still get answers.
  editor.send(json::object{{"type", "remove_participant"}, {"seq", 4}, {"id", ""}});
  EXPECT_EQ(text(last_error(editor), "code"), "invalid_argument");
}

TEST(ConnectionEnd, AMessageOverTheLimitIsTooLarge) {
  tiny_site site;
  test_server srv(site, [](server_options& o) { o.max_message_bytes = 1024; });
  peer p(srv.port());
  ASSERT_FALSE(p.join(srv.editor_token(), "Ann").empty());
  p.send_raw(R"({"type":"look","pad":")" + std::string(2048, 'x') + "\"}");
  const json::object told = last_error(p);
  EXPECT_EQ(text(told, "code"), "too_large");
  EXPECT_NE(text(told, "message").find("1024 bytes (the server's --max-message-bytes)"), std::string::npos)
      << text(told, "message");
  expect_closed(p, 1009, "too_large");
}

TEST(ConnectionEnd, AStoppingServerIsStopping) {
  tiny_site site;
  test_server srv(site);
  peer p(srv.port());
  ASSERT_FALSE(p.join(srv.editor_token(), "Ann").empty());
  srv.get().stop();
  expect_closed(p, 1001, "stopping");
}

}  // namespace
}  // namespace roomcast::server
