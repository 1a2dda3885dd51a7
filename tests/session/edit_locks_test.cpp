#include "server/session/edit_locks.hpp"

#include <gtest/gtest.h>

#include "server/session/participants.hpp"

namespace roomcast::server {
namespace {

using std::chrono::milliseconds;

// Ann and Bob, and locks on a clock the test moves by hand.
class EditLocks : public ::testing::Test {
 protected:
  EditLocks() : locks_([this] { return now_; }, milliseconds(5000)) {
    list_.resize(2);
    list_[0].id = "c1";
    list_[0].name = "Ann";
    list_[1].id = "c2";
    list_[1].name = "Bob";
  }
  participant& ann() { return list_[0]; }
  participant& bob() { return list_[1]; }

  edit_locks::clock::time_point now_ = edit_locks::clock::time_point{} + std::chrono::hours(1);
  edit_locks locks_;
  std::vector<participant> list_;
};

TEST_F(EditLocks, OthersAreRefusedWithTheHoldersNameAndTheHolderIsNot) {
  locks_.lock(ann(), {"m3", "l1"});
  EXPECT_EQ(edit_locks::refusal(list_, "c2", {"m1", "l1"}), "l1 is being edited by Ann");
  EXPECT_FALSE(edit_locks::refusal(list_, "c1", {"m3", "l1"}));
  EXPECT_FALSE(edit_locks::refusal(list_, "c2", {"m1"}));
}

TEST_F(EditLocks, UnlockReleasesSomeOrAll) {
  locks_.lock(ann(), {"m1", "m2", "m3"});
  const std::vector<std::string> some{"m2", "m9"};
  EXPECT_TRUE(edit_locks::unlock(ann(), &some));
  EXPECT_EQ(ann().locks.size(), 2u);
  EXPECT_FALSE(edit_locks::unlock(ann(), &some));
  EXPECT_TRUE(edit_locks::unlock(ann(), nullptr));
  EXPECT_TRUE(ann().locks.empty());
}

TEST_F(EditLocks, ALockFallsIdleUnlessEditedOrRenewed) {
  locks_.lock(ann(), {"m1", "m2"});
  EXPECT_EQ(locks_.next_expiry(list_), now_ + milliseconds(5000));
  now_ += milliseconds(3000);
  locks_.edited(ann(), {"m1"});
  now_ += milliseconds(2000);
  EXPECT_TRUE(locks_.expire(list_));  // m2 went idle; m1 was edited 2 s ago
  ASSERT_EQ(ann().locks.size(), 1u);
  EXPECT_EQ(ann().locks[0].object, "m1");
  EXPECT_EQ(locks_.next_expiry(list_), now_ + milliseconds(3000));
  now_ += milliseconds(2999);
  locks_.lock(ann(), {"m1"});  // a renewal
  now_ += milliseconds(4999);
  EXPECT_FALSE(locks_.expire(list_));
  now_ += milliseconds(1);
  EXPECT_TRUE(locks_.expire(list_));
  EXPECT_FALSE(locks_.next_expiry(list_));
}

TEST_F(EditLocks, EditsOfObjectsUnderOneHoldNameIt) {
  locks_.lock(ann(), {"m1", "m2"});
  const std::uint64_t hold = locks_.edited(ann(), {"m1", "m2"});
  EXPECT_NE(hold, 0u);
  EXPECT_EQ(locks_.edited(ann(), {"m2"}), hold);
  locks_.lock(ann(), {"m1", "m3"});  // m1 renewed in its hold, m3 in a new one
  EXPECT_EQ(locks_.edited(ann(), {"m1"}), hold);
  EXPECT_EQ(locks_.edited(ann(), {"m1", "m3"}), 0u);
  EXPECT_EQ(locks_.edited(ann(), {"m1", "m4"}), 0u);
  EXPECT_EQ(locks_.edited(bob(), {"m1"}), 0u);
}

TEST_F(EditLocks, ARemovedObjectIsReleased) {
  locks_.lock(ann(), {"m1", "m2"});
  EXPECT_TRUE(edit_locks::release(list_, "m1"));
  EXPECT_FALSE(edit_locks::release(list_, "m1"));
  EXPECT_FALSE(edit_locks::refusal(list_, "c2", {"m1"}));
  EXPECT_TRUE(edit_locks::refusal(list_, "c2", {"m2"}));
}

}  // namespace
}  // namespace roomcast::server
