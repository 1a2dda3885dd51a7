#pragma once

// What the edit suites share: a server on the tiny site with two editors,
// Ann and Bob, joined to its lobby; the answer to one of Ann's edits; the
// scene a newcomer is welcomed with.

#include <gtest/gtest.h>

#include <cstdint>
#include <string>

#include <boost/json.hpp>

#include "tests/e2e/peer.hpp"
#include "tests/e2e/server_test_support.hpp"

namespace roomcast::test {

// The scene someone joining with `token` now is welcomed with, and the
// level's name in `level` when asked.
inline boost::json::value scene_now(std::uint16_t port, const std::string& token, std::string* level = nullptr) {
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

}  // namespace roomcast::test
