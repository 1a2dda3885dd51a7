// held_messages: what a session announces waits for the disk, in the order
// it was made, and the senders of ops the disk refused are told instead.
#include "server/session/held_messages.hpp"

#include <gtest/gtest.h>

#include <memory>
#include <string>
#include <vector>

namespace roomcast::server {
namespace {

// A client that keeps what it is sent.
struct recording_client final : session_client {
  std::vector<std::string> got;
  void deliver_text(std::shared_ptr<const std::string> text, bool) override { got.push_back(*text); }
  void deliver_scene(std::shared_ptr<const scene_snapshot>) override {}
  void disconnect(end_code) override {}
};

class HeldMessages : public ::testing::Test {
 protected:
  // An applied of op `op_seq` (0: an answer) to ann and bob, sent by ann.
  held_messages::message applied(std::uint64_t op_seq, const std::string& text) {
    held_messages::message m;
    m.op_seq = op_seq;
    m.to = {ann, bob};
    m.sender = ann;
    m.re = std::uint32_t(op_seq);
    m.text = std::make_shared<const std::string>(text);
    return m;
  }
  held_messages::message answer_to_bob(const std::string& text) {
    held_messages::message m;
    m.to = {bob};
    m.text = std::make_shared<const std::string>(text);
    return m;
  }

  std::shared_ptr<recording_client> ann = std::make_shared<recording_client>();
  std::shared_ptr<recording_client> bob = std::make_shared<recording_client>();
  held_messages held;
};

TEST_F(HeldMessages, WithoutADiskEverythingGoesAtOnce) {
  held.hold(applied(1, "a1"));
  held.hold(answer_to_bob("e"));
  EXPECT_EQ(ann->got, (std::vector<std::string>{"a1"}));
  EXPECT_EQ(bob->got, (std::vector<std::string>{"a1", "e"}));
}

TEST_F(HeldMessages, AnAppliedWaitsForItsOpAndAnswersKeepTheirPlaceBehindIt) {
  held.start_at(0);
  held.hold(applied(1, "a1"));
  held.hold(answer_to_bob("e"));  // made after op 1: waits behind it
  held.hold(applied(2, "a2"));
  EXPECT_TRUE(ann->got.empty());
  EXPECT_TRUE(bob->got.empty()) << "the answer waits behind the applied before it";
  held.release(1);
  EXPECT_EQ(ann->got, (std::vector<std::string>{"a1"}));
  EXPECT_EQ(bob->got, (std::vector<std::string>{"a1", "e"}));
  held.release(2);
  EXPECT_EQ(bob->got, (std::vector<std::string>{"a1", "e", "a2"}));
  // An op already on the disk, with nothing before it: at once.
  held.release(5);
  held.hold(applied(3, "a3"));
  EXPECT_EQ(ann->got, (std::vector<std::string>{"a1", "a2", "a3"}));
}

TEST_F(HeldMessages, AnOlderReleaseTakesNothingBack) {
  held.start_at(0);
  held.hold(applied(1, "a1"));
  held.hold(applied(2, "a2"));
  held.release(2);
  held.release(1);  // a flush that ended late says less than is known
  held.hold(applied(2, "again"));
  EXPECT_EQ(ann->got, (std::vector<std::string>{"a1", "a2", "again"}));
}

TEST_F(HeldMessages, TheSendersOfRefusedOpsAreToldAndNobodyElseSeesThem) {
  held.start_at(0);
  held.hold(applied(1, "a1"));
  held.hold(applied(2, "a2"));
  held.hold(answer_to_bob("e"));
  held.hold(applied(3, "a3"));
  held.refuse_after(1, [](std::uint64_t op_seq, std::optional<std::uint32_t> re) {
    return "refused " + std::to_string(op_seq) + " re " + std::to_string(re.value_or(0));
  });
  EXPECT_EQ(ann->got, (std::vector<std::string>{"a1", "refused 2 re 2", "refused 3 re 3"}));
  EXPECT_EQ(bob->got, (std::vector<std::string>{"a1", "e"})) << "bob is not told of ops that never were";
  // Nothing waits any more.
  held.hold(applied(9, "a9"));
  EXPECT_EQ(bob->got.back(), "a9");
}

TEST_F(HeldMessages, AClientThatLeftIsSkipped) {
  held.start_at(0);
  held.hold(applied(1, "a1"));
  bob.reset();
  held.release(1);
  EXPECT_EQ(ann->got, (std::vector<std::string>{"a1"}));
}

}  // namespace
}  // namespace roomcast::server
