#include "level/edit_history.hpp"

#include <gtest/gtest.h>

#include <boost/json.hpp>

namespace roomcast::level {
namespace {

namespace json = boost::json;
using std::chrono::milliseconds;

// An edit history on a clock the test moves by hand.
class EditHistory : public ::testing::Test {
 protected:
  EditHistory() : history_([this] { return now_; }) {}

  void wait(milliseconds d) { now_ += d; }

  // An applied op of `name` on `target`; its inverse carries the op number,
  // so a test can tell which edit a step takes back.
  applied_edit op(const char* name, const std::string& target, const char* verb = "moved") {
    applied_edit a;
    a.op = json::object{{"op", name}, {"id", target}};
    a.inverse = json::object{{"op", name}, {"id", target}, {"undoes", next_seq_}};
    a.changes = {{target, verb}};
    a.updates_only = std::string_view(name).starts_with("update_");
    return a;
  }
  // `by` made `a` under `hold` (0: none), as op number next_seq_.
  void held(undo_stacks& mine, const history_author& by, applied_edit a, std::uint64_t hold) {
    history_.edited(mine, by, a, next_seq_++, hold);
  }
  // `by` made `name` on `target`, as op number next_seq_.
  std::uint64_t edit(undo_stacks& mine, const history_author& by, const char* name, const std::string& target,
                     const char* verb = "moved") {
    history_.edited(mine, by, op(name, target, verb), next_seq_);
    return next_seq_++;
  }
  // Takes a step and applies it, as the session does; the message when refused.
  std::string undo(undo_stacks& mine, const history_author& by, bool redo = false) {
    auto taken = history_.take(mine, by, redo);
    if (auto* no = std::get_if<undo_refused>(&taken)) return no->message;
    const history_step& s = std::get<history_step>(taken);
    history_.undone(mine, by, redo, op("update_model", s.targets.front()), next_seq_++);
    return "";
  }
  static std::int64_t undoes(const history_step& s) { return s.op.at("undoes").to_number<std::int64_t>(); }

  history_clock::time_point now_ = history_clock::time_point{} + std::chrono::hours(1);
  edit_history history_;
  std::uint64_t next_seq_ = 1;
  history_author ann_{"c1", "Ann"}, bob_{"c2", "Bob"};
  undo_stacks anns_, bobs_;
};

TEST_F(EditHistory, UpdatesOfOneObjectWithinTheWindowAreOneStep) {
  edit(anns_, ann_, "update_model", "m1");
  wait(milliseconds(600));
  edit(anns_, ann_, "update_model", "m1");
  wait(milliseconds(999));  // the window runs from the last update of the run
  const std::uint64_t last = edit(anns_, ann_, "update_model", "m1");
  ASSERT_EQ(anns_.undo.size(), 1u);
  EXPECT_EQ(undoes(anns_.undo[0]), 1) << "the step keeps the state before the first update";
  EXPECT_EQ(anns_.undo[0].op_seq, last);
}

TEST_F(EditHistory, AnUpdateAfterTheWindowIsANewStep) {
  edit(anns_, ann_, "update_model", "m1");
  wait(edit_history::default_merge_window);
  edit(anns_, ann_, "update_model", "m1");
  ASSERT_EQ(anns_.undo.size(), 2u);
  EXPECT_EQ(undoes(anns_.undo[1]), 2);
}

TEST_F(EditHistory, OnlyUpdatesOfTheSameObjectMerge) {
  edit(anns_, ann_, "update_model", "m1");
  edit(anns_, ann_, "update_model", "m2");
  edit(anns_, ann_, "add_model", "m3");
  edit(anns_, ann_, "update_model", "m3");
  EXPECT_EQ(anns_.undo.size(), 4u);
}

TEST_F(EditHistory, UndoAndRedoTakeAMergedRunBackAndForthAsOneStep) {
  edit(anns_, ann_, "add_model", "m2");
  edit(anns_, ann_, "update_model", "m1");
  wait(milliseconds(100));
  edit(anns_, ann_, "update_model", "m1");
  ASSERT_EQ(anns_.undo.size(), 2u);

  EXPECT_EQ(undo(anns_, ann_), "");
  EXPECT_EQ(anns_.undo.size(), 1u);
  ASSERT_EQ(anns_.redo.size(), 1u);
  EXPECT_EQ(undo(anns_, ann_, true), "");
  EXPECT_EQ(anns_.undo.size(), 2u);
  EXPECT_TRUE(anns_.redo.empty());
  EXPECT_EQ(undo(anns_, ann_), "");
  EXPECT_EQ(undo(anns_, ann_), "");
  EXPECT_EQ(undo(anns_, ann_), "undo: nothing to undo");
  EXPECT_EQ(anns_.redo.size(), 2u);
}

TEST_F(EditHistory, AnEditAfterAnUndoStartsANewStepAndDropsTheRedo) {
  edit(anns_, ann_, "update_model", "m1");
  edit(anns_, ann_, "update_model", "m2");
  ASSERT_EQ(undo(anns_, ann_), "");
  edit(anns_, ann_, "update_model", "m1");  // within the window of the first, but after an undo
  EXPECT_EQ(anns_.undo.size(), 2u);
  EXPECT_TRUE(anns_.redo.empty());
  EXPECT_EQ(undo(anns_, ann_, true), "redo: nothing to redo");
}

TEST_F(EditHistory, UndoIsRefusedWhenSomeoneElseChangedTheObjectLater) {
  edit(bobs_, bob_, "update_model", "m1");  // before Ann's edit: no conflict
  edit(anns_, ann_, "update_model", "m1");
  edit(anns_, ann_, "update_model", "m2");
  wait(milliseconds(5000));
  edit(bobs_, bob_, "remove_model", "m2", "removed");
  EXPECT_EQ(undo(anns_, ann_), "m2 was removed by Bob (c2) since; undo refused");
  // The refused step is gone: the next undo reaches the edit before it.
  EXPECT_EQ(undo(anns_, ann_), "");
  EXPECT_EQ(undo(anns_, ann_), "undo: nothing to undo");
}

TEST_F(EditHistory, TheConflictTakesTheCodeAndNamesTheLightsInWords) {
  edit(anns_, ann_, "set_sun", "sun");
  edit(bobs_, bob_, "set_sun", "sun", "changed");
  auto taken = history_.take(anns_, ann_, false);
  ASSERT_TRUE(std::holds_alternative<undo_refused>(taken));
  EXPECT_EQ(std::get<undo_refused>(taken).why, undo_refusal::conflict);
  EXPECT_EQ(std::get<undo_refused>(taken).message, "the sun was changed by Bob (c2) since; undo refused");
}

TEST_F(EditHistory, SomeoneElsesUpdateBetweenEndsTheRun) {
  edit(anns_, ann_, "update_model", "m1");
  edit(bobs_, bob_, "update_model", "m1");
  edit(anns_, ann_, "update_model", "m1");
  EXPECT_EQ(anns_.undo.size(), 2u);
}

TEST_F(EditHistory, OnesOwnLaterChangesNeverConflict) {
  edit(anns_, ann_, "update_model", "m1");
  edit(anns_, ann_, "update_light", "l1");
  edit(anns_, ann_, "remove_model", "m1");
  EXPECT_EQ(undo(anns_, ann_), "");
  EXPECT_EQ(undo(anns_, ann_), "");
  EXPECT_EQ(undo(anns_, ann_), "");
}

TEST_F(EditHistory, OldStepsFallOffBeyondTheLimit) {
  edit_history small([this] { return now_; }, edit_history::default_merge_window, 2);
  for (const char* target : {"m1", "m2", "m3"})
    small.edited(anns_, ann_, op("add_model", target), next_seq_++);
  ASSERT_EQ(anns_.undo.size(), 2u);
  EXPECT_EQ(anns_.undo[0].targets, (std::vector<std::string>{"m2"}));
}

TEST_F(EditHistory, ChangesNameTheLastChangeOfEachObjectAndHowLongAgo) {
  edit(anns_, ann_, "update_model", "m1");
  wait(milliseconds(300));
  edit(bobs_, bob_, "update_model", "m1");
  wait(milliseconds(250));
  EXPECT_EQ(history_.changes_json(),
            (json::object{
                {"m1", json::object{{"by", "c2"}, {"name", "Bob"}, {"verb", "moved"}, {"ago_ms", 250}}}}));
  history_.forget_changes();
  EXPECT_TRUE(history_.changes_json().empty());
}

// A batch changing several objects, as apply_edit reports one: its inverse
// lists the members' inverses last first.
applied_edit batch_of(std::vector<std::string> targets, std::uint64_t seq) {
  applied_edit a;
  a.op = json::object{{"op", "batch"}};
  json::array inverses;
  for (auto t = targets.rbegin(); t != targets.rend(); ++t)
    inverses.push_back(json::object{{"op", "update_model"}, {"id", *t}});
  a.inverse = json::object{{"op", "batch"}, {"ops", std::move(inverses)}, {"undoes", seq}};
  for (std::string& t : targets) a.changes.push_back({std::move(t), "moved"});
  a.updates_only = true;
  return a;
}

TEST_F(EditHistory, ABatchIsOneStepAndSomeoneElsesChangeToAnyMemberRefusesItsUndo) {
  history_.edited(anns_, ann_, batch_of({"m1", "m2", "m3"}, next_seq_), next_seq_);
  ++next_seq_;
  ASSERT_EQ(anns_.undo.size(), 1u);
  EXPECT_EQ(anns_.undo[0].targets, (std::vector<std::string>{"m1", "m2", "m3"}));
  edit(bobs_, bob_, "update_model", "m3");
  EXPECT_EQ(undo(anns_, ann_), "m3 was moved by Bob (c2) since; undo refused");
}

TEST_F(EditHistory, OnlyABatchOfTheSameObjectsJoinsABatchWithoutAHold) {
  history_.edited(anns_, ann_, batch_of({"m1", "m2"}, 1), next_seq_++);
  history_.edited(anns_, ann_, batch_of({"m1", "m2"}, 2), next_seq_++);
  history_.edited(anns_, ann_, batch_of({"m1"}, 3), next_seq_++);
  ASSERT_EQ(anns_.undo.size(), 2u);
  EXPECT_EQ(undoes(anns_.undo[0]), 1);
}

TEST_F(EditHistory, UpdatesUnderOneHoldAreOneStepHoweverFarApart) {
  held(anns_, ann_, batch_of({"m1", "m2"}, 1), 7);
  wait(milliseconds(60'000));
  held(anns_, ann_, op("update_model", "m2"), 7);
  wait(milliseconds(60'000));
  held(anns_, ann_, batch_of({"m2", "m1"}, 3), 7);
  ASSERT_EQ(anns_.undo.size(), 1u);
  EXPECT_EQ(undoes(anns_.undo[0]), 1);
  EXPECT_EQ(anns_.undo[0].op.at("ops").as_array().size(), 2u);
  // Another hold starts a new step; an edit without one does not join a held step.
  held(anns_, ann_, op("update_model", "m1"), 8);
  held(anns_, ann_, op("update_model", "m1"), 0);
  EXPECT_EQ(anns_.undo.size(), 3u);
}

// Each object's inverse comes from the first edit of it in the hold.
TEST_F(EditHistory, AnObjectFirstChangedLaterInAHoldJoinsItsStep) {
  held(anns_, ann_, op("update_model", "m1"), 7);
  held(anns_, ann_, batch_of({"m1", "l1", "m2"}, 2), 7);
  held(anns_, ann_, op("update_light", "l1"), 7);
  ASSERT_EQ(anns_.undo.size(), 1u);
  const history_step& step = anns_.undo[0];
  EXPECT_EQ(step.targets, (std::vector<std::string>{"m1", "l1", "m2"}));
  const json::array& ops = step.op.at("ops").as_array();
  ASSERT_EQ(ops.size(), 3u);
  EXPECT_EQ(ops[0].at("undoes"), 1);  // m1's state before the hold
  EXPECT_EQ(ops[1].at("id"), "m2");   // the batch's inverse lists m2 before l1
  EXPECT_EQ(ops[2].at("id"), "l1");
  EXPECT_FALSE(ops[2].as_object().contains("undoes"));
}

}  // namespace
}  // namespace roomcast::level
