// Replacing and deleting an uploaded asset over real sockets: a replaced
// file is what every participant sees next, without an edit, and a file a
// running session's level uses cannot be deleted.

#include <gtest/gtest.h>

#include <boost/json/parse.hpp>
#include <filesystem>
#include <string>

#include "tests/e2e/peer.hpp"
#include "tests/e2e/server_test_support.hpp"

namespace roomcast::server {
namespace {

namespace fs = std::filesystem;
using test::http_call;
using test::peer;
using test::test_server;
using test::tiny_site;

// An upright white panel facing +Z, `half` metres each way from its centre.
std::string panel(double half) {
  const std::string h = std::to_string(half);
  return "v -" + h + " -" + h + " 0\nv " + h + " -" + h + " 0\nv " + h + " " + h + " 0\nv -" + h + " " + h +
         " 0\nvn 0 0 1\nf 1//1 2//1 3//1 4//1\n";
}

TEST(AssetReplace, BothPagesSeeTheReplacedMeshWithoutAnEdit) {
  tiny_site site;
  test_server srv(site);
  const auto up = http_call(srv.port(), "POST", "/api/assets?name=panel.obj", panel(0.1), srv.editor_token());
  ASSERT_EQ(up.status, 201) << up.body;
  peer a(srv.port()), b(srv.port());
  a.join(srv.editor_token(), "Ann");
  b.join(srv.viewer_token(), "Vi");
  a.edit(R"({"op":"add_model","asset":"assets/uploads/panel.obj","position":[0,0.5,1.5],"pivot":"center"})",
         1);
  ASSERT_TRUE(a.next("applied"));
  ASSERT_TRUE(b.next("applied"));
  const double small_a = a.settled_brightness(), small_b = b.settled_brightness();

  // The same name, a panel filling the view: PUT replaces it.
  const auto put = http_call(srv.port(), "PUT", "/api/assets?name=panel.obj", panel(3.0), srv.editor_token());
  ASSERT_EQ(put.status, 200) << put.body;
  EXPECT_EQ(boost::json::parse(put.body).at("asset"), "assets/uploads/panel.obj");
  const double big_a = a.settled_brightness(), big_b = b.settled_brightness();
  EXPECT_GT(big_a, small_a + 20) << small_a << " -> " << big_a;
  EXPECT_GT(big_b, small_b + 20) << small_b << " -> " << big_b;
  EXPECT_FALSE(b.skipped_a("applied"));  // no edit was made

  // A newcomer loads the new file too.
  peer c(srv.port());
  c.join(srv.viewer_token(), "Cy");
  EXPECT_NEAR(c.settled_brightness(), big_b, 5.0);

  // A replacement that does not load changes nothing.
  const auto bad =
      http_call(srv.port(), "PUT", "/api/assets?name=panel.obj", "f 1 2 3\n", srv.editor_token());
  EXPECT_EQ(bad.status, 422) << bad.body;
  EXPECT_EQ(test::read_file(site.levels() / "assets/uploads/panel.obj"), panel(3.0));
  // Nothing to replace: 404; a viewer may not: 403.
  EXPECT_EQ(http_call(srv.port(), "PUT", "/api/assets?name=none.obj", panel(1), srv.editor_token()).status,
            404);
  EXPECT_EQ(http_call(srv.port(), "PUT", "/api/assets?name=panel.obj", panel(1), srv.viewer_token()).status,
            403);
}

TEST(AssetReplace, DeleteIsRefusedNamingTheLevelAndSessionWhileUsedThenAllowed) {
  tiny_site site;
  test_server srv(site);
  ASSERT_EQ(
      http_call(srv.port(), "POST", "/api/assets?name=panel.obj", panel(0.5), srv.editor_token()).status,
      201);
  peer a(srv.port());
  a.join(srv.editor_token(), "Ann");
  a.edit(R"({"op":"add_model","asset":"assets/uploads/panel.obj","position":[0,0,1]})", 1);
  auto added = a.next("applied");
  ASSERT_TRUE(added);
  const fs::path file = site.levels() / "assets/uploads/panel.obj";

  const auto refused = http_call(srv.port(), "DELETE", "/api/assets?name=panel.obj", "", srv.editor_token());
  EXPECT_EQ(refused.status, 409) << refused.body;
  const std::string message(boost::json::parse(refused.body).at("error").at("message").as_string());
  EXPECT_NE(message.find("assets/uploads/panel.obj is in use by the level \"tiny\" of the session \"lobby\""),
            std::string::npos)
      << message;
  EXPECT_TRUE(fs::exists(file));
  EXPECT_EQ(http_call(srv.port(), "DELETE", "/api/assets?name=panel.obj", "", srv.viewer_token()).status,
            403);

  const std::string id(added->at("op").at("id").as_string());
  a.edit(R"({"op":"remove_model","id":")" + id + "\"}", 2);
  ASSERT_TRUE(a.next("applied"));
  const auto deleted = http_call(srv.port(), "DELETE", "/api/assets?name=panel.obj", "", srv.editor_token());
  EXPECT_EQ(deleted.status, 200) << deleted.body;
  EXPECT_FALSE(fs::exists(file));
  EXPECT_EQ(http_call(srv.port(), "GET", "/api/assets", "", "").body.find("panel.obj"), std::string::npos);
  EXPECT_EQ(http_call(srv.port(), "DELETE", "/api/assets?name=panel.obj", "", srv.editor_token()).status,
            404);
  EXPECT_EQ(http_call(srv.port(), "DELETE", "/api/assets?name=../x.obj", "", srv.editor_token()).status, 400);
}

}  // namespace
}  // namespace roomcast::server
