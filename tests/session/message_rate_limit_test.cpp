#include "server/session/message_rate_limit.hpp"

#include <gtest/gtest.h>

namespace roomcast::server {
namespace {

using namespace std::chrono_literals;
using clock = message_rate_limit::clock;

TEST(MessageRateLimit, AllowsABurstOfTwiceTheRateThenDrops) {
  message_rate_limit limit(10);
  const auto now = clock::now();
  bool reply = false;
  for (int i = 0; i < 20; ++i) EXPECT_TRUE(limit.take(now, false, reply));
  EXPECT_FALSE(limit.take(now, false, reply));
  EXPECT_TRUE(reply);
  EXPECT_EQ(limit.refusal(), "more than 10 messages a second: 1 dropped so far");
}

TEST(MessageRateLimit, RefillsAtTheRate) {
  message_rate_limit limit(10);
  auto now = clock::now();
  bool reply = false;
  for (int i = 0; i < 20; ++i) limit.take(now, false, reply);
  EXPECT_FALSE(limit.take(now, false, reply));
  now += 100ms;  // one token
  EXPECT_TRUE(limit.take(now, false, reply));
  EXPECT_FALSE(limit.take(now, false, reply));
}

TEST(MessageRateLimit, RepliesToEveryDroppedSeqButToTheRestOnceASecond) {
  message_rate_limit limit(1);
  auto now = clock::now();
  bool reply = false;
  limit.take(now, false, reply);
  limit.take(now, false, reply);
  EXPECT_FALSE(limit.take(now, false, reply));
  EXPECT_TRUE(reply);
  EXPECT_FALSE(limit.take(now, false, reply));
  EXPECT_FALSE(reply);
  EXPECT_FALSE(limit.take(now, true, reply));
  EXPECT_TRUE(reply);
  EXPECT_EQ(limit.refusal(), "more than 1 messages a second: 3 dropped so far");
}

}  // namespace
}  // namespace roomcast::server
