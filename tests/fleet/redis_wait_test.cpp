// A node started before its Redis waits for it (--redis-wait) instead of
// exiting at the first failed PING: the order a container fleet or a reboot
// starts its parts in is nobody's to choose.
#include <gtest/gtest.h>

#include <chrono>
#include <future>
#include <memory>
#include <string>
#include <thread>

#include "tests/e2e/peer.hpp"
#include "tests/e2e/server_test_support.hpp"
#include "tests/fleet/redis_process.hpp"
#include "tests/test_support.hpp"

namespace roomcast::server {
namespace {

using namespace std::chrono_literals;

TEST(redis_wait, a_node_started_before_redis_waits_for_it_and_serves) {
  if (!test::have_redis_server()) GTEST_SKIP() << "redis-server is not installed";
  test::temp_dir scratch;
  test::tiny_site site;
  test::redis_process redis(scratch.path() / "redis");
  redis.kill();  // down, its port kept
  // The node starts first; Redis comes a second later on the port it names.
  auto node = std::async(std::launch::async, [&] {
    return std::make_unique<test::test_server>(site, [&](server_options& o) {
      o.redis = redis.url();
      o.node_id = "late";
      o.redis_wait_seconds = 30;
    });
  });
  ASSERT_EQ(node.wait_for(1s), std::future_status::timeout) << "the node did not wait for Redis";
  redis.start();
  auto srv = node.get();
  test::peer p(srv->port());
  EXPECT_FALSE(p.join(srv->editor_token(), "Ann").empty());
}

TEST(redis_wait, a_redis_that_never_answers_fails_the_start_naming_the_wait) {
  if (!test::have_redis_server()) GTEST_SKIP() << "redis-server is not installed";
  test::temp_dir scratch;
  test::tiny_site site;
  test::redis_process redis(scratch.path() / "redis");
  redis.kill();  // a port nobody answers on
  std::string error;
  try {
    test::test_server srv(site, [&](server_options& o) {
      o.redis = redis.url();
      o.redis_wait_seconds = 1;
    });
  } catch (const std::exception& e) {
    error = e.what();
  }
  EXPECT_NE(error.find("waited 1 s, --redis-wait"), std::string::npos) << error;
}

}  // namespace
}  // namespace roomcast::server
