// Three roomcast nodes behind nginx configured by scripts/fleet-nginx-conf
// (docs/scale-out.md "Routing"): nginx hashes the session in the query onto
// a ring of nodes, so sessions spread over the nodes, every client of one
// session lands on one node, and a node that goes moves only its own
// sessions, to the survivors. The nodes share no state here (no Redis): a
// moved session is made anew on its new node.
//
// ROOMCAST_FLEET_SESSIONS (default 30) sets how many sessions; the spread
// and the sessions moved are printed (the figures of docs/scale-out.md).
#include <unistd.h>

#include <gtest/gtest.h>

#include <cstdio>
#include <cstdlib>
#include <iostream>
#include <map>
#include <memory>
#include <optional>

#include <boost/json.hpp>

#include "tests/e2e/child_server.hpp"
#include "tests/e2e/nginx_process.hpp"
#include "tests/e2e/peer.hpp"
#include "tests/e2e/server_test_support.hpp"

namespace roomcast::server {
namespace {

namespace json = boost::json;
using test::child_server;
using test::http_call;
using test::text;

constexpr const char* admin_token = "fleet-admin";
// The first session's (lobby's) editor token on every node.
constexpr const char* lobby_token = "fleet-lobby-editor";

int session_count() {
  const char* v = std::getenv("ROOMCAST_FLEET_SESSIONS");
  const int n = v ? std::atoi(v) : 30;
  return n > 0 && n <= 3000 ? n : 30;
}

// What scripts/fleet-nginx-conf prints for these arguments; empty when it failed.
std::string fleet_conf(const std::string& args) {
  const std::string command = std::string(ROOMCAST_SOURCE_DIR) + "/scripts/fleet-nginx-conf " + args;
  std::FILE* out = ::popen(command.c_str(), "r");
  if (!out) return {};
  std::string conf;
  char buf[4096];
  for (std::size_t n; (n = std::fread(buf, 1, sizeof buf, out)) > 0;) conf.append(buf, n);
  return ::pclose(out) == 0 ? conf : std::string();
}

json::object parse_object(const std::string& body) {
  boost::system::error_code ec;
  json::value v = json::parse(body, ec);
  return !ec && v.is_object() ? v.as_object() : json::object{};
}

// The token in a link ".../?session=...#token=...".
std::string token_of(const std::string& link) {
  const auto at = link.find("token=");
  return at == std::string::npos ? std::string() : link.substr(at + 6);
}

// The nodes and nginx in front, on loopback.
struct fleet {
  // `max_conns`: the connections nginx lets one node take at once.
  explicit fleet(int sessions, int max_conns = 100) {
    nginx_port = test::free_port();
    const std::string url = "http://127.0.0.1:" + std::to_string(nginx_port);
    std::string upstreams;
    for (int i = 1; i <= 3; ++i) {
      const std::string id = "rc" + std::to_string(i);
      nodes.emplace(id, std::make_unique<child_server>(child_server::options{
                            site.levels(),
                            dir.path() / ("state-" + id),
                            {"--node-id", id, "--admin-token", admin_token, "--token", lobby_token,
                             "--trusted-proxy", "127.0.0.1", "--public-url", url, "--max-sessions",
                             std::to_string(sessions + 1), "--log-level", "warn"},
                            {}}));
      upstreams += " 127.0.0.1:" + std::to_string(nodes.at(id)->port());
    }
    std::filesystem::create_directories(dir.path() / "nginx");
    conf = fleet_conf("--prefix " + (dir.path() / "nginx").string() + " --workers 1 --max-conns " +
                      std::to_string(max_conns) + (::geteuid() == 0 ? " --user root" : "") +
                      " --listen 127.0.0.1:" + std::to_string(nginx_port) + upstreams);
    if (!conf.empty()) nginx.emplace(dir.path() / "nginx", conf);
  }

  // POST /api/sessions?session=NAME through nginx: the status and the answer.
  std::pair<int, json::object> make(const std::string& session) const {
    const auto r = http_call(nginx_port, "POST", "/api/sessions?session=" + session, R"({"level":"default"})",
                             admin_token);
    return {r.status, parse_object(r.body)};
  }

  // The node a WebSocket client through nginx joins `session` on (welcome's
  // node), or "" when it did not join.
  std::string join_node(const std::string& session, const std::string& token) const {
    test::ws_client c(nginx_port, std::nullopt, "/ws?session=" + session);
    const auto welcome = c.join(token, 64, 48, session);
    return welcome ? text(*welcome, "node") : std::string();
  }

  test::tiny_site site;
  test::temp_dir dir;
  std::uint16_t nginx_port = 0;
  std::map<std::string, std::unique_ptr<child_server>> nodes;
  std::string conf;
  std::optional<test::nginx_process> nginx;
};

std::string counts(const std::map<std::string, int>& by_node) {
  std::string out;
  for (const auto& [node, n] : by_node) out += (out.empty() ? "" : " ") + node + "=" + std::to_string(n);
  return out;
}

TEST(FleetRouting, SessionsSpreadOverTheRingAndADeadNodeMovesOnlyItsOwn) {
  if (!test::have_nginx()) GTEST_SKIP() << "nginx is not installed";
  const int sessions = session_count();
  fleet f(sessions);
  ASSERT_FALSE(f.conf.empty()) << "scripts/fleet-nginx-conf failed";
  ASSERT_NE(f.conf.find("hash $roomcast_route consistent;"), std::string::npos) << f.conf;
  ASSERT_TRUE(f.nginx->wait_listening(f.nginx_port)) << f.conf;

  // Each session is made on the node its name hashes to, and its links name nginx.
  std::map<std::string, std::string> placed, token;  // session -> node, viewer token
  std::map<std::string, int> by_node;
  for (int i = 0; i < sessions; ++i) {
    const std::string s = "s" + std::to_string(i);
    const auto [status, made] = f.make(s);
    ASSERT_EQ(status, 201) << s << ": " << json::serialize(made);
    placed[s] = text(made, "node");
    token[s] = token_of(text(made, "viewer_link"));
    ASSERT_TRUE(f.nodes.count(placed[s])) << json::serialize(made);
    ASSERT_TRUE(
        text(made, "viewer_link").starts_with("http://127.0.0.1:" + std::to_string(f.nginx_port) + "/?"))
        << json::serialize(made);
    ++by_node[placed[s]];
  }
  std::cout << "[ spread   ] " << sessions << " sessions over 3 nodes: " << counts(by_node) << std::endl;
  EXPECT_EQ(by_node.size(), 3u) << counts(by_node);
  // Each node lists exactly the sessions placed on it (and its first, lobby).
  for (const auto& [id, node] : f.nodes) {
    const auto list = http_call(node->port(), "GET", "/api/sessions", "", admin_token);
    const auto listed = parse_object(list.body).at("sessions").as_array();
    EXPECT_EQ(int(listed.size()), by_node[id] + 1) << id;
    for (const auto& entry : listed) {
      EXPECT_EQ(text(entry.as_object(), "node"), id);
      const std::string s = text(entry.as_object(), "session");
      if (s != "lobby") {
        EXPECT_EQ(placed[s], id) << s;
      }
    }
  }

  // Every client of a session lands where the session is.
  for (int i = 0; i < sessions; ++i) {
    const std::string s = "s" + std::to_string(i);
    EXPECT_EQ(f.join_node(s, token[s]), placed[s]) << s;
    EXPECT_EQ(f.join_node(s, token[s]), placed[s]) << s;
  }

  // rc2 goes. Its sessions hash onward to the survivors, where they are made
  // anew; every other session stays, so making it again is a conflict there.
  f.nodes.at("rc2")->kill();
  std::map<std::string, std::string> remade;  // session -> the node that made it again
  for (int i = 0; i < sessions; ++i) {
    const std::string s = "s" + std::to_string(i);
    const auto [status, made] = f.make(s);
    if (placed[s] != "rc2") {
      EXPECT_EQ(status, 409) << s << " was on " << placed[s] << ": " << json::serialize(made);
      continue;
    }
    ASSERT_EQ(status, 201) << s << ": " << json::serialize(made);
    remade[s] = text(made, "node");
    token[s] = token_of(text(made, "viewer_link"));
  }
  // Where clients land now: a session moved when that is not where it was.
  int moved = 0;
  std::map<std::string, int> after;
  for (int i = 0; i < sessions; ++i) {
    const std::string s = "s" + std::to_string(i);
    const std::string now = f.join_node(s, token[s]);
    ++after[now];
    if (now == placed[s]) continue;
    ++moved;
    EXPECT_EQ(placed[s], "rc2") << s << " moved from " << placed[s] << " to " << now;
    EXPECT_TRUE(now == "rc1" || now == "rc3") << s << " on " << now;
    EXPECT_EQ(now, remade[s]) << s;
  }
  std::cout << "[ node kill] rc2 killed: " << moved << " of " << sessions << " sessions moved (rc2 held "
            << by_node["rc2"] << "); now " << counts(after) << std::endl;
  EXPECT_EQ(moved, by_node["rc2"]);
}

// lobby exists on every node with the same editor token, so a client joins
// it wherever nginx sends it and welcome says where that was.
TEST(FleetRouting, ANodeAtMaxConnsSpillsNewConnectionsOntoTheNextOfTheRing) {
  if (!test::have_nginx()) GTEST_SKIP() << "nginx is not installed";
  fleet f(1, 2);
  ASSERT_FALSE(f.conf.empty()) << "scripts/fleet-nginx-conf failed";
  ASSERT_NE(f.conf.find("max_conns=2;"), std::string::npos) << f.conf;
  ASSERT_TRUE(f.nginx->wait_listening(f.nginx_port)) << f.conf;
  const auto connect = [&] {
    auto c = std::make_unique<test::ws_client>(f.nginx_port, std::nullopt, "/ws?session=lobby");
    const auto welcome = c->join(lobby_token, 64, 48, "lobby");
    return std::pair{std::move(c), welcome ? text(*welcome, "node") : std::string()};
  };
  const std::string home = f.join_node("lobby", lobby_token);
  ASSERT_TRUE(f.nodes.count(home)) << home;

  // Two connections fill the lobby's node; the third goes to the next node.
  auto [a, a_node] = connect();
  auto [b, b_node] = connect();
  EXPECT_EQ(a_node, home);
  EXPECT_EQ(b_node, home);
  auto [c, spill] = connect();
  EXPECT_TRUE(f.nodes.count(spill) && spill != home) << "spilled to \"" << spill << "\" from " << home;

  // Once one leaves, new connections go home again.
  a->close();
  a.reset();
  std::string again;
  for (int i = 0; i < 200 && again != home; ++i) again = connect().second;
  EXPECT_EQ(again, home);

  // The node a crowd spills onto is the one the session moves to when its
  // node goes: the next of the ring.
  b.reset();
  c.reset();
  f.nodes.at(home)->kill();
  EXPECT_EQ(f.join_node("lobby", lobby_token), spill);
}

}  // namespace
}  // namespace roomcast::server
