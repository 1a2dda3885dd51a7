// What a server behind a proxy in front of several says about itself and
// takes from the proxy: its node id (welcome, /metrics, GET /api/sessions)
// and the session named in the query of POST /api/sessions, which nginx
// hashes on (docs/scale-out.md).

#include <unistd.h>

#include <gtest/gtest.h>

#include <boost/json.hpp>

#include "tests/e2e/peer.hpp"
#include "tests/e2e/server_test_support.hpp"

namespace roomcast::server {
namespace {

namespace json = boost::json;
using test::http_call;
using test::test_server;
using test::text;
using test::tiny_site;

json::object parse_object(const std::string& body) {
  boost::system::error_code ec;
  json::value v = json::parse(body, ec);
  return !ec && v.is_object() ? v.as_object() : json::object{};
}

// The session names GET /api/sessions lists.
std::vector<std::string> session_names(const test_server& srv) {
  const auto list = http_call(srv.port(), "GET", "/api/sessions", "", srv.admin_token());
  const json::object answer = parse_object(list.body);
  std::vector<std::string> names;
  for (const auto& s : answer.at("sessions").as_array()) names.emplace_back(s.at("session").as_string());
  return names;
}

TEST(Node, TheNodeIdIsInWelcomeMetricsAndTheSessionList) {
  tiny_site site;
  test_server srv(site, [](server_options& o) { o.node_id = "rc-7.east"; });
  EXPECT_EQ(srv.get().node_id(), "rc-7.east");

  test::ws_client c(srv.port());
  const auto welcome = c.join(srv.editor_token());
  ASSERT_TRUE(welcome);
  EXPECT_EQ(text(*welcome, "node"), "rc-7.east");

  const auto metrics = test::http_request(srv.port(), "/metrics");
  EXPECT_NE(metrics.body.find("\nroomcast_node_info{node=\"rc-7.east\"} 1\n"), std::string::npos)
      << metrics.body;

  const auto made =
      http_call(srv.port(), "POST", "/api/sessions", R"({"level":"default"})", srv.admin_token());
  ASSERT_EQ(made.status, 201) << made.body;
  EXPECT_EQ(text(parse_object(made.body), "node"), "rc-7.east");
  const auto list = http_call(srv.port(), "GET", "/api/sessions", "", srv.admin_token());
  const auto sessions = parse_object(list.body).at("sessions").as_array();
  ASSERT_EQ(sessions.size(), 2u) << list.body;
  for (const auto& s : sessions) EXPECT_EQ(text(s.as_object(), "node"), "rc-7.east") << list.body;
}

TEST(Node, WithoutNodeIdTheNodeIsTheHostName) {
  char host[256] = {};
  ASSERT_EQ(::gethostname(host, sizeof host - 1), 0);
  tiny_site site;
  test_server srv(site);
  test::ws_client c(srv.port());
  const auto welcome = c.join(srv.editor_token());
  ASSERT_TRUE(welcome);
  EXPECT_EQ(text(*welcome, "node"), host);
}

TEST(Node, ABadNodeIdStopsTheStartWithTheRule) {
  tiny_site site;
  for (const std::string& bad : std::vector<std::string>{"rc 1", "rc1\"} 2", std::string(65, 'a'), "rc/1"}) {
    server_options o;
    o.port = 0;
    o.levels_dir = site.levels();
    o.node_id = bad;
    o.state_dir.clear();
    roomcast::server::server s(o);
    const auto started = s.start();
    ASSERT_FALSE(started) << bad;
    EXPECT_TRUE(started.message().starts_with("--node-id: \"" + bad + "\" is not a node id"))
        << started.message();
  }
}

TEST(Node, PostSessionsTakesTheSessionNameFromTheQuery) {
  tiny_site site;
  test_server srv(site);
  const std::string admin = srv.admin_token();
  const auto from_query =
      http_call(srv.port(), "POST", "/api/sessions?session=q1", R"({"level":"default"})", admin);
  ASSERT_EQ(from_query.status, 201) << from_query.body;
  EXPECT_EQ(text(parse_object(from_query.body), "session"), "q1");
  EXPECT_TRUE(text(parse_object(from_query.body), "editor_link").find("?session=q1#token=") !=
              std::string::npos);

  // Both may name it when they agree.
  const auto both = http_call(srv.port(), "POST", "/api/sessions?session=q2",
                              R"({"level":"default","session":"q2"})", admin);
  ASSERT_EQ(both.status, 201) << both.body;
  EXPECT_EQ(text(parse_object(both.body), "session"), "q2");

  // Disagreeing is refused, naming both, and makes nothing.
  const auto differ = http_call(srv.port(), "POST", "/api/sessions?session=q3",
                                R"({"level":"default","session":"q4"})", admin);
  EXPECT_EQ(differ.status, 400);
  const json::object error = parse_object(differ.body).at("error").as_object();
  EXPECT_EQ(text(error, "code"), "invalid_argument");
  EXPECT_EQ(text(error, "message"),
            "session: the query names \"q3\" and the body \"q4\": name it once, or the same in both");

  // The query's name follows the session name rule, and a taken one is a conflict.
  const auto bad =
      http_call(srv.port(), "POST", "/api/sessions?session=a%2Fb", R"({"level":"default"})", admin);
  EXPECT_EQ(bad.status, 400) << bad.body;
  EXPECT_NE(bad.body.find("session: "), std::string::npos) << bad.body;
  EXPECT_EQ(http_call(srv.port(), "POST", "/api/sessions?session=q1", R"({"level":"default"})", admin).status,
            409);
  // The admin token is still needed.
  EXPECT_EQ(http_call(srv.port(), "POST", "/api/sessions?session=q5", R"({"level":"default"})", "").status,
            401);

  EXPECT_EQ(session_names(srv), (std::vector<std::string>{"lobby", "q1", "q2"}));
}

}  // namespace
}  // namespace roomcast::server
