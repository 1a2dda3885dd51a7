#pragma once

// What the edit suites share: a server on the tiny site with two editors,
// Ann and Bob, joined to its lobby; the answer to one of Ann's edits; the
// scene a newcomer is welcomed with; a server that is killed with kill -9
// and started again on its state, and ops applied to it one by one.

#include <gtest/gtest.h>

#include <cstdint>
#include <initializer_list>
#include <optional>
#include <string>
#include <string_view>

#include <boost/json.hpp>

#include "tests/e2e/child_server.hpp"
#include "tests/e2e/peer.hpp"
#include "tests/e2e/scene_model.hpp"
#include "tests/e2e/server_test_support.hpp"

namespace roomcast::test {

// The scene someone joining with `token` now is welcomed with, and the
// level's name in `level` when asked.
inline boost::json::value scene_now(std::uint16_t port, const std::string& token,
                                    std::string* level = nullptr) {
  peer look(port);
  EXPECT_FALSE(look.join(token, "Look").empty());
  if (level) *level = text(look.welcome, "level");
  return look.welcome.at("scene");
}

class two_editors : public ::testing::Test {
 protected:
  // The error Ann's edit `op` is answered with, or "" when it was applied.
  std::string refusal(const std::string& op, int seq) {
    ann.edit(op, seq);
    for (;;) {
      auto m = ann.next_text();
      if (!m) return "no answer";
      if (!m->contains("re") || m->at("re").to_number<int>() != seq) continue;
      return text(*m, "type") == "error" ? text(*m, "message") : "";
    }
  }

  tiny_site site;
  test_server srv{site};
  peer ann{srv.port()}, bob{srv.port()};
  std::string ann_id = ann.join(srv.editor_token(), "Ann");
  std::string bob_id = bob.join(srv.editor_token(), "Bob");
};

// The tiny site's server as a child process that keeps its sessions in a
// folder of its own, so that kill_and_restart() can end it with SIGKILL and
// start it again on what it left.
struct killable_server {
  tiny_site site;
  temp_dir state;
  std::optional<child_server> srv;

  killable_server() { start(); }
  void start() {
    srv.emplace(child_server::options{site.levels(), state.path() / "state", {"--log-level", "warn"}, {}});
  }
  // kill -9, then started again; the editor token, which the state keeps.
  std::string kill_and_restart() {
    std::string token = srv->editor_token();
    srv->kill();
    start();
    return token;
  }
};

// Each of `ops` sent by `p` in turn (seq counting on), and the op it was
// applied as folded into `scene` (scene_model.hpp).
inline void apply_all(peer& p, boost::json::object& scene, std::initializer_list<std::string_view> ops,
                      int& seq) {
  for (std::string_view op : ops) {
    p.edit(op, ++seq);
    auto applied = p.next("applied");
    ASSERT_TRUE(applied) << op;
    apply(scene, applied->at("op").as_object());
  }
}

}  // namespace roomcast::test
