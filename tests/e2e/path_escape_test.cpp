// Paths from clients that try to leave their root, on every entry point:
// asset and texture paths of edits, load_level and save_level names, the
// level of POST /api/sessions, upload names, static file URLs and --level.
// Each kind (../, %2e%2e, absolute, a symlink out, NUL, overlong names) is
// refused with a clear error, nothing outside the root is read or written,
// and the server goes on serving.

#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <iterator>
#include <string>
#include <vector>

#include <boost/json.hpp>

#include "codecs/image_encoders.hpp"
#include "renderer/image.hpp"
#include "renderer/image_io.hpp"
#include "tests/e2e/peer.hpp"
#include "tests/e2e/server_test_support.hpp"

namespace roomcast::server {
namespace {

namespace fs = std::filesystem;
namespace json = boost::json;
using namespace std::chrono_literals;
using test::http_call;
using test::http_request;
using test::peer;
using test::test_server;
using test::text;
using test::tiny_site;
using test::ws_client;

constexpr const char* secret_obj = "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n# secret\n";
constexpr const char* secret_level = R"({"format":"roomcast-level","version":1,"name":"secret","models":[]})";

std::string read_text(const fs::path& p) {
  std::ifstream in(p, std::ios::binary);
  return std::string((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
}

// A tiny site with a folder beside the levels holding files no client may
// reach, and symlinks inside the levels (and web) folders that lead there.
struct escape_site {
  escape_site() {
    site.dir.write("outside/secret.obj", secret_obj);
    site.dir.write("outside/secret.json", secret_level);
    render::image img(2, 2);
    for (auto& b : img.rgba) b = 99;
    auto png = render::encode_png(img);
    if (!png || !render::write_file(outside() / "secret.png", *png)) throw std::runtime_error("png");
    site.dir.write("outside/index.html", "secret page\n");
    fs::create_directory_symlink(outside(), levels() / "out");
    fs::create_symlink(outside() / "secret.obj", levels() / "evil.obj");
    fs::create_symlink(outside() / "secret.json", levels() / "evil.json");
    fs::create_symlink(outside() / "secret.png", levels() / "evil.png");
    fs::create_directory_symlink(outside(), site.web() / "outdir");
    // Level files inside whose own paths lead out.
    site.dir.write(
        "levels/sneaky.json",
        R"({"format":"roomcast-level","version":1,"name":"s","models":[{"asset":"../outside/secret.obj"}]})");
    site.dir.write(
        "levels/sneaky2.json",
        R"({"format":"roomcast-level","version":1,"name":"s","models":[{"asset":"out/secret.obj"}]})");
  }
  fs::path levels() const { return site.levels(); }
  fs::path outside() const { return site.dir.path() / "outside"; }
  // What lies outside is as it was, and nothing was added there.
  void expect_outside_untouched() const {
    EXPECT_EQ(read_text(outside() / "secret.obj"), secret_obj);
    EXPECT_EQ(read_text(outside() / "secret.json"), secret_level);
    std::size_t n = 0;
    for ([[maybe_unused]] const auto& e : fs::directory_iterator(outside())) ++n;
    EXPECT_EQ(n, 4u) << "a file was written outside the levels folder";
    EXPECT_FALSE(fs::exists(site.dir.path() / "up.json"));
    EXPECT_FALSE(fs::exists(fs::path("/tmp") / "roomcast-escape.json"));
  }
  tiny_site site;
};

// A JSON string of the text (NUL bytes as \u0000).
std::string quoted(const std::string& s) {
  return json::serialize(json::string(s));
}

std::string long_component(std::size_t n, const std::string& ext) {
  return std::string(n - ext.size(), 'a') + ext;
}
std::string long_path(std::size_t n, const std::string& ext) {
  std::string out;
  while (out.size() + 2 + ext.size() < n) out += "a/";
  return out + std::string(n - out.size() - ext.size(), 'a') + ext;
}

struct refusal {
  std::string path;
  const char* code;     // the protocol error code, or the HTTP status as text
  const char* message;  // a part of the message
};

// The escapes every path field is tried with; `ext` is the file type the field wants.
std::vector<refusal> escapes(const std::string& ext, const escape_site& s) {
  return {
      {"../outside/secret" + ext, "invalid_argument", "leaves the levels folder"},
      {"../../../../../../../../etc/passwd", "invalid_argument", "leaves the levels folder"},
      {"a/../../outside/secret" + ext, "invalid_argument", "leaves the levels folder"},
      // Text, not an encoding: a folder named "%2e%2e", which does not exist.
      {"%2e%2e/outside/secret" + ext, "asset_error", "%2e%2e/outside/secret"},
      {"%2e%2e%2foutside%2fsecret" + ext, "asset_error", "%2e%2e%2foutside%2fsecret"},
      {(s.outside() / ("secret" + ext)).string(), "invalid_argument", "is an absolute path"},
      {"/etc/passwd", "invalid_argument", "is an absolute path"},
      {"out/secret" + ext, "invalid_argument", "leaves the levels folder"},
      {"evil" + ext, "invalid_argument", "leaves the levels folder"},
      {"cube.obj" + std::string(1, '\0') + ext, "invalid_argument", "contains a NUL byte"},
      {std::string(1, '\0'), "invalid_argument", "contains a NUL byte"},
      {long_component(300, ext), "invalid_argument", "has a name longer than 255 bytes"},
      {long_component(256, ext), "invalid_argument", "has a name longer than 255 bytes"},
      {long_path(5000, ext), "invalid_argument", "is longer than 4096 bytes"},
  };
}

// Sends each op (made from a path) and checks the refusal; then that
// nothing was applied and the other client is still served.
void expect_refused(peer& a, ws_client& other, const std::vector<refusal>& cases,
                    const std::function<std::string(const std::string&)>& op) {
  int seq = 100;
  for (const refusal& c : cases) {
    a.send_raw(R"({"type":"edit","seq":)" + std::to_string(seq) + "," + op(quoted(c.path)) + "}");
    auto e = a.next("error");
    ASSERT_TRUE(e) << c.path.substr(0, 80);
    EXPECT_EQ(e->at("re").to_number<int>(), seq);
    EXPECT_EQ(text(*e, "code"), c.code) << c.path.substr(0, 80) << ": " << text(*e, "message");
    EXPECT_NE(text(*e, "message").find(c.message), std::string::npos)
        << c.path.substr(0, 80) << ": " << text(*e, "message");
    EXPECT_EQ(text(*e, "message").find("secret\n"), std::string::npos);
    ++seq;
  }
  EXPECT_FALSE(a.skipped_a("applied"));
  other.send(R"({"type":"set_camera","seq":77,"position":[0,0.5,3.3],"yaw":0,"pitch":0})");
  for (;;) {
    auto f = other.next_frame();
    ASSERT_TRUE(f) << "the other client is no longer served";
    other.ack(f->header.frame);
    if (f->header.seq == 77) break;
  }
}

TEST(PathEscape, AddModelAssetPaths) {
  escape_site s;
  test_server srv(s.site);
  peer a(srv.port());
  ASSERT_FALSE(a.join(srv.editor_token(), "Ann").empty());
  ws_client other(srv.port());
  ASSERT_TRUE(other.join(srv.viewer_token()));
  expect_refused(a, other, escapes(".obj", s),
                 [](const std::string& p) { return R"("op":"add_model","asset":)" + p; });
  // A symlink that stays inside is fine.
  fs::create_symlink(s.levels() / "cube.obj", s.levels() / "alias.obj");
  a.edit(R"({"op":"add_model","asset":"alias.obj"})", 1000);  // after the refused seqs
  EXPECT_TRUE(a.next("applied"));
  s.expect_outside_untouched();
}

TEST(PathEscape, AddSpriteTexturePaths) {
  escape_site s;
  test_server srv(s.site);
  peer a(srv.port());
  ASSERT_FALSE(a.join(srv.editor_token(), "Ann").empty());
  ws_client other(srv.port());
  ASSERT_TRUE(other.join(srv.viewer_token()));
  expect_refused(a, other, escapes(".png", s), [](const std::string& p) {
    return R"("op":"add_sprite","position":[0,0,0],"texture":)" + p;
  });
  s.expect_outside_untouched();
}

// What load_level, POST /api/sessions and --level all refuse, and why: a
// level is a plain name (level/names.hpp), so a path is no level name at
// all; a bare OBJ is a path like an asset's, confined like one.
std::vector<refusal> level_escapes(const escape_site& s) {
  const char* not_a_name = "is not a level name";
  return {
      {"../outside/secret", "invalid_argument", not_a_name},
      {"../../../../../../etc/passwd", "invalid_argument", not_a_name},
      {"..", "invalid_argument", not_a_name},
      {"%2e%2e/outside/secret", "invalid_argument", not_a_name},
      {"%2e%2e%2foutside%2fsecret", "invalid_argument", not_a_name},
      {(s.outside() / "secret").string(), "invalid_argument", not_a_name},
      {(s.outside() / "secret.json").string(), "invalid_argument", not_a_name},
      {"/etc/passwd", "invalid_argument", not_a_name},
      {"out/secret", "invalid_argument", not_a_name},
      {"evil", "invalid_argument", "leaves the levels folder"},
      {"evil.json", "invalid_argument", "leaves the levels folder"},
      {"sneaky", "invalid_argument", "leaves the levels folder"},
      {"sneaky2", "invalid_argument", "leaves the levels folder"},
      {"default" + std::string(1, '\0'), "invalid_argument", not_a_name},
      {std::string(300, 'a'), "invalid_argument", not_a_name},
      {long_path(4094, ""), "invalid_argument", not_a_name},
      {std::string(5000, 'a'), "invalid_argument", not_a_name},
      {"../outside/secret.obj", "invalid_argument", "leaves the levels folder"},
      {"%2e%2e/outside/secret.obj", "not_found", "no level"},
      {(s.outside() / "secret.obj").string(), "invalid_argument", "is an absolute path"},
      {"out/secret.obj", "invalid_argument", "leaves the levels folder"},
      {"evil.obj", "invalid_argument", "leaves the levels folder"},
      {"cube" + std::string(1, '\0') + ".obj", "invalid_argument", "contains a NUL byte"},
      {long_component(300, ".obj"), "invalid_argument", "has a name longer than 255 bytes"},
      {long_path(5000, ".obj"), "invalid_argument", "is longer than 4096 bytes"},
  };
}

TEST(PathEscape, LoadLevelNames) {
  escape_site s;
  test_server srv(s.site);
  peer a(srv.port());
  ASSERT_FALSE(a.join(srv.editor_token(), "Ann").empty());
  ws_client other(srv.port());
  ASSERT_TRUE(other.join(srv.viewer_token()));
  expect_refused(a, other, level_escapes(s),
                 [](const std::string& p) { return R"("op":"load_level","level":)" + p; });
  s.expect_outside_untouched();
}

TEST(PathEscape, SaveLevelNames) {
  escape_site s;
  test_server srv(s.site);
  peer a(srv.port());
  ASSERT_FALSE(a.join(srv.editor_token(), "Ann").empty());
  ws_client other(srv.port());
  ASSERT_TRUE(other.join(srv.viewer_token()));
  const char* not_a_name = "is not a level name";
  std::vector<refusal> cases = {
      {"../up", "invalid_argument", not_a_name},
      {"..", "invalid_argument", not_a_name},
      {"%2e%2e/up", "invalid_argument", not_a_name},
      {"%2e%2e%2fup", "invalid_argument", not_a_name},
      {"/tmp/roomcast-escape", "invalid_argument", not_a_name},
      {(s.site.dir.path() / "up").string(), "invalid_argument", not_a_name},
      {"out/secret", "invalid_argument", not_a_name},
      // The symlink's target must be neither written nor read (for the .bak).
      {"evil", "invalid_argument", "leaves the levels folder"},
      {"evil.json", "invalid_argument", "leaves the levels folder"},
      {"up" + std::string(1, '\0') + "x", "invalid_argument", not_a_name},
      {std::string(300, 'a'), "invalid_argument", not_a_name},
      {std::string(5000, 'a'), "invalid_argument", not_a_name},
  };
  expect_refused(a, other, cases, [](const std::string& p) { return R"("op":"save_level","level":)" + p; });
  EXPECT_TRUE(fs::is_symlink(s.levels() / "evil.json"));
  EXPECT_FALSE(fs::exists(s.levels() / "evil.json.bak"));
  s.expect_outside_untouched();
}

TEST(PathEscape, TheLevelFileReplacedByASymlinkOutIsNotSavedThrough) {
  escape_site s;
  test_server srv(s.site);
  peer a(srv.port());
  ASSERT_FALSE(a.join(srv.editor_token(), "Ann").empty());
  fs::remove(s.levels() / "default.json");
  fs::create_symlink(s.outside() / "secret.json", s.levels() / "default.json");
  a.edit(R"({"op":"save_level"})", 1);
  auto e = a.next("error");
  ASSERT_TRUE(e);
  EXPECT_EQ(text(*e, "code"), "invalid_argument");
  EXPECT_NE(text(*e, "message").find("leaves the levels folder"), std::string::npos) << text(*e, "message");
  EXPECT_FALSE(fs::exists(s.levels() / "default.json.bak"));
  s.expect_outside_untouched();
}

TEST(PathEscape, NewSessionLevels) {
  escape_site s;
  test_server srv(s.site);
  ws_client other(srv.port());
  ASSERT_TRUE(other.join(srv.viewer_token()));
  for (const refusal& c : level_escapes(s)) {
    const auto r = http_call(srv.port(), "POST", "/api/sessions", R"({"level":)" + quoted(c.path) + "}",
                             srv.admin_token());
    EXPECT_EQ(r.status, std::string(c.code) == "not_found" ? 404 : 400)
        << c.path.substr(0, 80) << ": " << r.body.substr(0, 300);
    EXPECT_NE(r.body.find(c.code), std::string::npos)
        << c.path.substr(0, 80) << ": " << r.body.substr(0, 300);
    EXPECT_NE(r.body.find(c.message), std::string::npos)
        << c.path.substr(0, 80) << ": " << r.body.substr(0, 300);
  }
  const auto list = http_call(srv.port(), "GET", "/api/sessions", "", srv.admin_token());
  EXPECT_EQ(list.body.find("secret"), std::string::npos) << list.body;
  other.send(R"({"type":"set_camera","seq":77,"position":[0,0.5,3.3],"yaw":0,"pitch":0})");
  for (;;) {
    auto f = other.next_frame();
    ASSERT_TRUE(f);
    other.ack(f->header.frame);
    if (f->header.seq == 77) break;
  }
  s.expect_outside_untouched();
}

test::http_reply upload(std::uint16_t port, const std::string& name_in_query, const std::string& token) {
  return http_call(port, "POST", "/api/assets?name=" + name_in_query, secret_obj, token);
}

TEST(PathEscape, UploadNames) {
  escape_site s;
  test_server srv(s.site);
  for (const std::string& name : std::vector<std::string>{
           "../x.obj", "..%2fx.obj", "%2e%2e%2fx.obj", "%2E%2E%2F%2E%2E%2Foutside%2Fx.obj", "%2e%2e", "..",
           "%2fetc%2fx.obj", "/tmp/x.obj", "%2Ftmp%2Fx.obj", "a%2fb.obj", "x%00.obj", "%00", "x.obj%00.png",
           long_component(101, ".obj"), long_component(300, ".obj"), long_component(5000, ".obj"),
           "..%5cx.obj", "%zz.obj"}) {
    const auto r = upload(srv.port(), name, srv.editor_token());
    EXPECT_EQ(r.status, 400) << name.substr(0, 80) << ": " << r.body;
    EXPECT_NE(r.body.find("invalid_argument"), std::string::npos) << name.substr(0, 80) << ": " << r.body;
  }
  EXPECT_FALSE(fs::exists(s.levels() / "assets" / "uploads"));
  s.expect_outside_untouched();
}

TEST(PathEscape, AnUploadsFolderThatIsASymlinkOutIsForbidden) {
  escape_site s;
  fs::create_directory(s.levels() / "assets");
  fs::create_directory_symlink(s.outside(), s.levels() / "assets" / "uploads");
  test_server srv(s.site);
  const auto r = upload(srv.port(), "new.obj", srv.editor_token());
  EXPECT_EQ(r.status, 403) << r.body;
  EXPECT_NE(r.body.find("leaves the levels folder"), std::string::npos) << r.body;
  EXPECT_FALSE(fs::exists(s.outside() / "new.obj"));
  s.expect_outside_untouched();
}

TEST(PathEscape, AnUploadNameThatIsASymlinkOutIsNotWrittenThrough) {
  escape_site s;
  fs::create_directories(s.levels() / "assets" / "uploads");
  // Dangling: the upload would create the file outside if it followed the link.
  fs::create_symlink(s.outside() / "made.obj", s.levels() / "assets" / "uploads" / "made.obj");
  fs::create_symlink(s.outside() / "secret.obj", s.levels() / "assets" / "uploads" / "old.obj");
  test_server srv(s.site);
  for (const char* name : {"made.obj", "old.obj"}) {
    const auto r = upload(srv.port(), name, srv.editor_token());
    EXPECT_TRUE(r.status == 409 || r.status == 403) << name << ": " << r.status << " " << r.body;
  }
  EXPECT_FALSE(fs::exists(s.outside() / "made.obj"));
  s.expect_outside_untouched();
}

TEST(PathEscape, StaticFileUrls) {
  escape_site s;
  test_server srv(s.site);
  const std::string outside = s.outside().string();
  for (const std::string& target : std::vector<std::string>{"/../outside/index.html",
                                                            "/../../../../etc/passwd",
                                                            "/%2e%2e/outside/index.html",
                                                            "/%2E%2E%2Foutside%2Findex.html",
                                                            "/..%2foutside/index.html",
                                                            "/.%2e/outside/index.html",
                                                            "/outdir/index.html",
                                                            "/outdir/",
                                                            "/outdir",
                                                            "//etc/passwd",
                                                            "/%2fetc/passwd",
                                                            "/" + outside + "/index.html",
                                                            "/%00",
                                                            "/index.html%00",
                                                            "/index.html%00.js",
                                                            "/" + std::string(300, 'a'),
                                                            "/" + std::string(256, 'a'),
                                                            "/" + long_path(5000, ".html"),
                                                            "/%2e%2e%5coutside%5cindex.html",
                                                            "/%c0%ae%c0%ae/outside/index.html"}) {
    const auto r = http_request(srv.port(), target);
    EXPECT_EQ(r.status, 404) << target.substr(0, 80);
    EXPECT_EQ(r.body.find("secret"), std::string::npos) << target.substr(0, 80);
  }
  // Queries are not paths.
  EXPECT_EQ(http_request(srv.port(), "/?x=../../outside/index.html").status, 200);
  EXPECT_EQ(http_request(srv.port(), "/healthz").status, 200);
}

TEST(PathEscape, StartLevel) {
  escape_site s;
  for (const refusal& c : level_escapes(s)) {
    // The same message as load_level and POST /api/sessions give.
    const std::string& message = c.message;
    try {
      test_server srv(s.site, [&, level = c.path](server_options& o) { o.level = level; });
      ADD_FAILURE() << "started on " << c.path.substr(0, 80);
    } catch (const std::runtime_error& e) {
      EXPECT_NE(std::string(e.what()).find(message), std::string::npos)
          << c.path.substr(0, 80) << ": " << e.what();
      EXPECT_NE(std::string(e.what()).find("--level"), std::string::npos) << e.what();
    }
  }
  s.expect_outside_untouched();
}

}  // namespace
}  // namespace roomcast::server
