#include "server/session/participants.hpp"

#include <gtest/gtest.h>

#include <set>

#include <boost/json.hpp>

namespace roomcast::server {
namespace {

// A connection that counts what it was sent.
struct counting_client : session_client {
  void deliver_text(std::shared_ptr<const std::string>, bool) override { ++texts; }
  void deliver_scene(std::shared_ptr<const scene_snapshot>) override { ++scenes; }
  void disconnect(end_code) override { ++disconnects; }
  int texts = 0, scenes = 0, disconnects = 0;
};

// A roster on a clock the test moves by hand, in a level with one model.
class Participants : public ::testing::Test {
 protected:
  Participants() : roster_([this] { return now_; }) { spawn_.position = {0, 1, 5}; }

  participants::arrival join(std::string name, participant_role role = participant_role::editor,
                             std::string resume = {}) {
    return roster_.join({std::move(name), role, {}, std::move(resume)}, spawn_,
                        [](const std::string& id) { return id == "m1"; });
  }

  // Their current connection leaves.
  bool leave(const std::string& id) {
    const participant* p = roster_.find(id);
    return roster_.leave(id, p ? p->connection : 0);
  }

  participants::clock::time_point now_{};
  level::camera_doc spawn_;
  participants roster_;
};

TEST_F(Participants, NewcomersGetTheNextIdTheSpawnAndAName) {
  const auto ann = join("Ann");
  ASSERT_TRUE(ann.who);
  EXPECT_FALSE(ann.resumed);
  EXPECT_EQ(ann.who->id, "c1");
  EXPECT_EQ(ann.who->name, "Ann");
  EXPECT_EQ(ann.who->camera, spawn_);
  EXPECT_EQ(ann.who->resume_token.size(), 32u);
  const auto guest = join("", participant_role::viewer);
  EXPECT_EQ(guest.who->id, "c2");
  EXPECT_EQ(guest.who->name, "Guest 2");
  EXPECT_EQ(roster_.size(), 2u);
}

TEST_F(Participants, ResumeKeepsIdentityCameraSelectionAndSteps) {
  participant& ann = *join("Ann").who;
  const participant before = ann;
  ann.camera.position = {3, 1, 2};
  ann.selection = "m1";
  ann.steps.undo.push_back({});
  const std::string token = ann.resume_token;
  ASSERT_TRUE(leave("c1"));
  EXPECT_EQ(roster_.size(), 0u);
  join("Bob");  // takes the next id, not Ann's

  now_ += participants::resume_window - std::chrono::seconds(1);
  const auto back = join("", participant_role::editor, token);
  ASSERT_TRUE(back.who);
  EXPECT_TRUE(back.resumed);
  EXPECT_EQ(back.who->id, "c1");
  EXPECT_EQ(back.who->name, "Ann");
  EXPECT_EQ(back.who->color, before.color);
  EXPECT_EQ(back.who->camera.position, (level::vec3{3, 1, 2}));
  EXPECT_EQ(back.who->selection, "m1");
  EXPECT_EQ(back.who->steps.undo.size(), 1u);
  EXPECT_EQ(back.who->resume_token, token);
}

TEST_F(Participants, AResumeWhileTheOldConnectionIsOpenTakesItOver) {
  auto old_link = std::make_shared<counting_client>();
  participant& ann = *roster_
                          .join({"Ann", participant_role::editor, old_link, {}}, spawn_,
                                [](const std::string&) { return true; })
                          .who;
  ann.selection = "m1";
  const std::string token = ann.resume_token;
  const std::uint64_t old_connection = ann.connection;
  roster_.set_max(1);  // a takeover needs no place of its own

  const auto back = join("", participant_role::editor, token);
  ASSERT_TRUE(back.who);
  EXPECT_TRUE(back.resumed);
  EXPECT_EQ(back.who->id, "c1");
  EXPECT_EQ(back.who->selection, "m1");
  EXPECT_EQ(back.replaced, old_link);  // the caller ends it
  EXPECT_NE(back.who->connection, old_connection);
  EXPECT_EQ(roster_.size(), 1u);
  // The old connection's end, when the server sees it, leaves them present.
  EXPECT_FALSE(roster_.leave("c1", old_connection));
  EXPECT_TRUE(roster_.find("c1"));
  EXPECT_TRUE(roster_.leave("c1", back.who->connection));
}

TEST_F(Participants, ResumeRenamesOnlyWhenANameIsGiven) {
  participant& ann = *join("Ann").who;
  const std::string token = ann.resume_token;
  leave("c1");
  EXPECT_EQ(join("Annie", participant_role::editor, token).who->name, "Annie");
}

TEST_F(Participants, AResumedEditorWithTheViewerLinkHasNothingToUndo) {
  participant& ann = *join("Ann").who;
  ann.steps.undo.push_back({});
  ann.steps.redo.push_back({});
  const std::string token = ann.resume_token;
  leave("c1");
  const auto back = join("", participant_role::viewer, token);
  EXPECT_TRUE(back.resumed);
  EXPECT_EQ(back.who->role, participant_role::viewer);
  EXPECT_TRUE(back.who->steps.undo.empty());
  EXPECT_TRUE(back.who->steps.redo.empty());
}

TEST_F(Participants, ASelectionOfAnObjectSinceRemovedIsDroppedOnResume) {
  participant& ann = *join("Ann").who;
  ann.selection = "m9";
  const std::string token = ann.resume_token;
  leave("c1");
  EXPECT_FALSE(join("", participant_role::editor, token).who->selection);
}

TEST_F(Participants, AfterTheResumeWindowATokenMakesANewcomer) {
  const std::string token = join("Ann").who->resume_token;
  leave("c1");
  now_ += participants::resume_window;
  const auto later = join("Ann", participant_role::editor, token);
  EXPECT_FALSE(later.resumed);
  EXPECT_EQ(later.who->id, "c2");
  EXPECT_NE(later.who->resume_token, token);
}

TEST_F(Participants, EveryoneWearsAnotherColourAndALeaversColourIsHandedOutAgain) {
  std::set<std::string> colors;
  for (int i = 0; i < 12; ++i) colors.insert(join("p" + std::to_string(i)).who->color);
  EXPECT_EQ(colors.size(), 12u);
  const std::string third = roster_.find("c3")->color;
  leave("c3");
  EXPECT_EQ(join("Zoe").who->color, third);
}

TEST_F(Participants, AFullSessionRefusesAndAPlaceFreesUpOnLeave) {
  roster_.set_max(2);
  join("Ann");
  join("Bob");
  const auto refused = join("Cy");
  EXPECT_FALSE(refused.who);
  EXPECT_EQ(roster_.size(), 2u);
  leave("c1");
  EXPECT_TRUE(join("Cy").who);
}

TEST_F(Participants, DroppingARoleRemovesItsHoldersForGoodButKeepsTheAsker) {
  const std::string viewer_token = join("Vi", participant_role::viewer).who->resume_token;
  leave("c1");
  join("Ann");
  join("Bob");
  const auto dropped = roster_.drop_role(participant_role::editor, "c2");
  ASSERT_EQ(dropped.size(), 1u);
  EXPECT_EQ(dropped[0].id, "c3");
  EXPECT_TRUE(roster_.find("c2"));
  EXPECT_FALSE(roster_.find("c3"));
  // Viewers were not dropped: the one away may still resume.
  EXPECT_TRUE(join("", participant_role::viewer, viewer_token).resumed);
  roster_.drop_role(participant_role::viewer, "c2");
  EXPECT_EQ(roster_.size(), 1u);
}

TEST_F(Participants, MessagesReachLiveConnectionsOnlyAndEditorsWhenAsked) {
  auto editor = std::make_shared<counting_client>();
  auto viewer = std::make_shared<counting_client>();
  auto gone = std::make_shared<counting_client>();
  roster_.join({"Ann", participant_role::editor, editor, {}}, spawn_,
               [](const std::string&) { return true; });
  roster_.join({"Vi", participant_role::viewer, viewer, {}}, spawn_, [](const std::string&) { return true; });
  roster_.join({"Bo", participant_role::editor, gone, {}}, spawn_, [](const std::string&) { return true; });
  gone.reset();
  const auto text = std::make_shared<const std::string>("{}");
  roster_.send_all(text, false);
  roster_.send_editors(text);
  EXPECT_EQ(editor->texts, 2);
  EXPECT_EQ(viewer->texts, 1);
}

TEST_F(Participants, PresenceListsEveryoneWithTheirSelection) {
  participant& ann = *join("Ann").who;
  ann.selection = "m1";
  join("Vi", participant_role::viewer);
  const boost::json::array list = roster_.to_json();
  ASSERT_EQ(list.size(), 2u);
  EXPECT_EQ(list[0].at("id"), "c1");
  EXPECT_EQ(list[0].at("role"), "editor");
  EXPECT_EQ(list[0].at("selection"), "m1");
  EXPECT_TRUE(list[1].at("selection").is_null());
  EXPECT_EQ(list[1].at("role"), "viewer");
}

TEST_F(Participants, ARemovedObjectIsNobodysSelectionAndANewLevelStartsEveryoneAfresh) {
  participant& ann = *join("Ann").who;
  ann.selection = "m1";
  ann.steps.undo.push_back({});
  ann.camera.position = {9, 9, 9};
  EXPECT_FALSE(roster_.deselect("m2"));
  EXPECT_TRUE(roster_.deselect("m1"));
  EXPECT_FALSE(ann.selection);
  ann.selection = "m1";
  level::camera_doc elsewhere;
  elsewhere.position = {1, 2, 3};
  roster_.start_afresh(elsewhere);
  EXPECT_FALSE(ann.selection);
  EXPECT_TRUE(ann.steps.undo.empty());
  EXPECT_EQ(ann.camera, elsewhere);
}

TEST_F(Participants, RemovingOneOfSeveralSelectedKeepsTheRestAndPresenceListsThem) {
  participant& ann = *join("Ann").who;
  set_selection(ann, {"m1", "m2", "m3"});
  EXPECT_TRUE(roster_.deselect("m1"));
  EXPECT_EQ(ann.selection, "m2");
  EXPECT_EQ(selected(ann), (std::vector<std::string>{"m2", "m3"}));
  EXPECT_FALSE(roster_.deselect("m1"));
  ann.locks.push_back({"m2", 1, {}});
  const boost::json::array list = roster_.to_json();
  const boost::json::object& entry = list.at(0).as_object();
  EXPECT_EQ(entry.at("selection"), "m2");
  EXPECT_EQ(entry.at("selections"), (boost::json::array{"m2", "m3"}));
  EXPECT_EQ(entry.at("locks"), (boost::json::array{"m2"}));
  // Leaving releases the locks at once; the selection is kept to resume.
  const std::string token = ann.resume_token;
  ASSERT_TRUE(leave(ann.id));
  participant& back = *join("Ann", participant_role::editor, token).who;
  EXPECT_TRUE(back.locks.empty());
  EXPECT_EQ(back.selection, std::nullopt) << "m2 is not in the level the test's roster sees";
}

}  // namespace
}  // namespace roomcast::server
