#include "server/net/api_handler.hpp"

#include <gtest/gtest.h>

#include <filesystem>
#include <string>
#include <vector>

#include <boost/asio/connect.hpp>
#include <boost/asio/ip/tcp.hpp>
#include <boost/asio/write.hpp>
#include <boost/beast/core/flat_buffer.hpp>
#include <boost/beast/http.hpp>
#include <boost/json.hpp>

#include "codecs/image_encoders.hpp"
#include "level/asset_upload.hpp"
#include "tests/e2e/server_test_support.hpp"

namespace roomcast::server {
namespace {

namespace fs = std::filesystem;
namespace asio = boost::asio;
namespace beast = boost::beast;
namespace http = beast::http;
namespace json = boost::json;
using test::http_call;
using test::http_request;
using test::test_server;
using test::tiny_site;

constexpr const char* triangle_obj = "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n";

struct reply {
  int status = 0;
  std::string content_type;
  json::value body;
};

// Sends `head` (request line and headers, without the blank line) and `body`
// as they are, so a test can declare a length it does not send.
reply send_raw(std::uint16_t port, const std::string& head, const std::string& body) {
  asio::io_context ioc;
  asio::ip::tcp::socket socket(ioc);
  socket.connect({asio::ip::make_address("127.0.0.1"), port});
  asio::write(socket, asio::buffer(head + "\r\n"));
  boost::system::error_code ec;
  if (!body.empty()) asio::write(socket, asio::buffer(body), ec);
  beast::flat_buffer buffer;
  http::response_parser<http::string_body> parser;
  parser.body_limit(1 << 20);
  http::read(socket, buffer, parser, ec);
  reply out;
  out.status = int(parser.get().result_int());
  out.content_type = std::string(parser.get()[http::field::content_type]);
  out.body = json::parse(parser.get().body(), ec);
  return out;
}

reply upload(std::uint16_t port, const std::string& name_in_query, const std::string& bytes,
             const std::string& token) {
  std::string head = "POST /api/assets?name=" + name_in_query +
                     " HTTP/1.1\r\nHost: 127.0.0.1\r\nConnection: close\r\n"
                     "Content-Length: " +
                     std::to_string(bytes.size()) + "\r\n";
  if (!token.empty()) head += "Authorization: Bearer " + token + "\r\n";
  return send_raw(port, head, bytes);
}

std::string error_code_of(const reply& r) {
  if (!r.body.is_object()) return "(not JSON)";
  const auto* e = r.body.as_object().if_contains("error");
  if (!e || !e->is_object() || !e->as_object().contains("code")) return "(no error)";
  return std::string(e->as_object().at("code").as_string());
}

std::string error_message_of(const reply& r) {
  if (error_code_of(r).front() == '(') return {};
  return std::string(r.body.as_object().at("error").as_object().at("message").as_string());
}

std::string png_bytes() {
  render::image img(2, 2);
  for (auto& b : img.rgba) b = 128;
  auto png = render::encode_png(img);
  return std::string(png->begin(), png->end());
}

fs::path uploads(const tiny_site& site) {
  return site.levels() / "assets" / "uploads";
}

bool uploads_empty(const tiny_site& site) {
  std::error_code ec;
  return !fs::exists(uploads(site), ec) || fs::is_empty(uploads(site), ec);
}

TEST(Api, LevelsListsJsonFilesDirectlyUnderTheRoot) {
  tiny_site site;
  site.dir.write("levels/b.json", "{}");
  site.dir.write("levels/default.json.bak", "{}");
  site.dir.write("levels/.hidden.json", "{}");
  site.dir.write("levels/sub/deep.json", "{}");
  site.dir.write("outside.json", "{}");
  fs::create_symlink(site.dir.path() / "outside.json", site.levels() / "link.json");
  test_server srv(site);
  const auto r = http_call(srv.port(), "GET", "/api/levels", "", srv.editor_token());
  EXPECT_EQ(r.status, 200);
  EXPECT_EQ(r.content_type, "application/json");
  EXPECT_EQ(json::parse(r.body), json::parse(R"({"levels":[{"name":"b","file":"b.json"},
                                                 {"name":"default","file":"default.json"}]})"));
}

TEST(Api, AssetsListsModelsAndTexturesRecursively) {
  tiny_site site;
  site.dir.write("levels/assets/house.obj", triangle_obj);
  site.dir.write("levels/assets/ghost.png", "x");
  site.dir.write("levels/assets/house.mtl", "newmtl a\n");
  site.dir.write("levels/a/b/c/d/e/f/g/h/i/j/too_deep.obj", triangle_obj);
  site.dir.write("levels/.git/x.obj", triangle_obj);
  site.dir.write("secret/out.obj", triangle_obj);
  fs::create_symlink(site.dir.path() / "secret" / "out.obj", site.levels() / "out.obj");
  fs::create_directory_symlink(site.dir.path() / "secret", site.levels() / "secret_dir");
  fs::create_symlink(site.levels() / "cube.obj", site.levels() / "assets" / "inside.obj");
  test_server srv(site);
  const auto r = http_call(srv.port(), "GET", "/api/assets", "", srv.editor_token());
  EXPECT_EQ(r.status, 200);
  EXPECT_EQ(json::parse(r.body), json::parse(R"({"models":["assets/house.obj","assets/inside.obj","cube.obj"],
                                                 "textures":["assets/ghost.png"],"textured":[],
                                                 "texture_images":{},
                                                 "bytes":{"assets/ghost.png":1,"assets/house.obj":32,
                                                          "assets/inside.obj":164,"cube.obj":164},
                                                 "triangles":{}})"));
}

TEST(Api, AssetListMarksTheModelsWithTexturesAndNamesTheirImages) {
  tiny_site site;
  // Two materials on one image, one with texture options (the file name is
  // the line's end), one image in a subfolder, one outside the levels folder.
  site.dir.write("levels/assets/crate.mtl",
                 "newmtl wood\nKd 1 1 1\nmap_Kd crate.jpg\nnewmtl lid\nmap_Kd -s 2 2 1 crate.jpg\n"
                 "newmtl side\nmap_Kd maps/side.png\nnewmtl stolen\nmap_Kd ../../secret.png\n");
  site.dir.write("levels/assets/crate.obj", std::string("mtllib crate.mtl\nusemtl wood\n") + triangle_obj);
  site.dir.write("levels/assets/plain.mtl", "newmtl grey\nKd 0.5 0.5 0.5\n");
  site.dir.write("levels/assets/plain.obj", std::string("mtllib plain.mtl\nusemtl grey\n") + triangle_obj);
  // A library outside the levels folder is not read, whatever it says.
  site.dir.write("secret.mtl", "newmtl t\nmap_Kd x.png\n");
  site.dir.write("levels/assets/sneaky.obj", std::string("mtllib ../../secret.mtl\n") + triangle_obj);
  test_server srv(site);
  const auto listed = json::parse(http_call(srv.port(), "GET", "/api/assets", "", srv.editor_token()).body);
  EXPECT_EQ(listed.as_object().at("textured"), json::parse(R"(["assets/crate.obj"])"));
  EXPECT_EQ(listed.as_object().at("texture_images"),
            json::parse(R"({"assets/crate.obj":["assets/crate.jpg","assets/maps/side.png"]})"));
}

TEST(Api, ListingsNeedASessionsTokenOrTheAdminToken) {
  tiny_site site;
  test_server srv(site);
  for (const char* path : {"/api/levels", "/api/assets"}) {
    const auto stranger = http_request(srv.port(), path);
    EXPECT_EQ(stranger.status, 401) << path;
    EXPECT_EQ(stranger.field("www-authenticate"), "Bearer") << path;
    EXPECT_EQ(json::parse(stranger.body).at("error").at("code"), "unauthorized") << path;
    EXPECT_EQ(http_call(srv.port(), "GET", path, "", "not-a-token").status, 401) << path;
    // A token in the query is no credential: only the header is read.
    EXPECT_EQ(http_request(srv.port(), std::string(path) + "?token=" + srv.editor_token()).status, 401);
    for (const std::string& token : {srv.editor_token(), srv.viewer_token(), srv.get().admin_token()})
      EXPECT_EQ(http_call(srv.port(), "GET", path, "", token).status, 200) << path;
  }
}

// The headers every answer carries, and the page's own policy.
TEST(Api, EveryAnswerCarriesTheSecurityHeadersAndThePageItsPolicy) {
  tiny_site site;
  test_server srv(site);
  const auto page = http_request(srv.port(), "/?session=lobby");
  const auto script = http_request(srv.port(), "/app.js");
  const auto api = http_call(srv.port(), "GET", "/api/levels", "", srv.editor_token());
  const auto missing = http_request(srv.port(), "/nothing-here");
  const auto api_error = http_request(srv.port(), "/api/assets");
  ASSERT_EQ(page.status, 200);
  ASSERT_EQ(script.status, 200);
  ASSERT_EQ(missing.status, 404);
  for (auto* r : {&page, &script, &api, &missing, &api_error}) {
    EXPECT_EQ(r->field("x-content-type-options"), "nosniff") << r->body;
    EXPECT_EQ(r->field("referrer-policy"), "no-referrer") << r->body;
    EXPECT_FALSE(r->fields.contains("strict-transport-security")) << "HSTS only over HTTPS";
  }
  const std::string csp = page.field("content-security-policy");
  for (const char* part : {"default-src 'none'", "script-src 'self'", "style-src 'self'",
                           "img-src 'self' blob:", "connect-src 'self'", "frame-ancestors 'none'"})
    EXPECT_NE(csp.find(part), std::string::npos) << part << " in " << csp;
  EXPECT_EQ(csp.find("unsafe"), std::string::npos) << csp;
  EXPECT_EQ(page.field("cache-control"), "no-store");
  EXPECT_FALSE(script.fields.contains("content-security-policy"));
}

TEST(Api, UnknownRoutesAndMethodsAreJsonErrors) {
  tiny_site site;
  test_server srv(site);
  const auto missing = http_request(srv.port(), "/api/nothing");
  EXPECT_EQ(missing.status, 404);
  EXPECT_EQ(missing.content_type, "application/json");
  EXPECT_EQ(http_request(srv.port(), "/api/levels", "DELETE").status, 405);
  EXPECT_EQ(http_request(srv.port(), "/api/levels", "HEAD").status, 401);  // no token
}

TEST(Api, UploadOfAValidObjIsStoredAndListed) {
  tiny_site site;
  test_server srv(site);
  const auto r = upload(srv.port(), "tri.obj", triangle_obj, srv.editor_token());
  ASSERT_EQ(r.status, 201) << error_message_of(r);
  EXPECT_EQ(r.body.as_object().at("asset"), "assets/uploads/tri.obj");
  EXPECT_TRUE(r.body.as_object().at("warnings").is_array());
  EXPECT_TRUE(fs::is_regular_file(uploads(site) / "tri.obj"));
  const auto listed = json::parse(http_call(srv.port(), "GET", "/api/assets", "", srv.editor_token()).body);
  EXPECT_EQ(listed.as_object().at("models"), json::parse(R"(["assets/uploads/tri.obj","cube.obj"])"));
  // No temporary is left beside it.
  EXPECT_EQ(std::distance(fs::directory_iterator(uploads(site)), fs::directory_iterator()), 1);
}

TEST(Api, UploadsMayBeLargerThanOtherBodies) {
  tiny_site site;
  test_server srv(site);
  // 3 MiB, over the 1 MiB of other routes: comments around one triangle.
  std::string obj;
  while (obj.size() < (3u << 20)) obj += "# " + std::string(1000, 'c') + "\n";
  obj += triangle_obj;
  const auto r = upload(srv.port(), "padded.obj", obj, srv.editor_token());
  ASSERT_EQ(r.status, 201) << error_message_of(r);
  EXPECT_EQ(fs::file_size(uploads(site) / "padded.obj"), obj.size());
}

TEST(Api, UploadOfAnExistingNameIsAConflict) {
  tiny_site site;
  test_server srv(site);
  ASSERT_EQ(upload(srv.port(), "tri.obj", triangle_obj, srv.editor_token()).status, 201);
  const auto again =
      upload(srv.port(), "tri.obj", "v 0 0 0\nv 2 0 0\nv 0 2 0\nf 1 2 3\n", srv.editor_token());
  EXPECT_EQ(again.status, 409);
  EXPECT_EQ(error_code_of(again), "conflict");
}

TEST(Api, ObjUploadFindsAnMtlUploadedBefore) {
  tiny_site site;
  test_server srv(site);
  ASSERT_EQ(upload(srv.port(), "red.mtl", "newmtl red\nKd 1 0 0\n", srv.editor_token()).status, 201);
  const auto r = upload(srv.port(), "red.obj", std::string("mtllib red.mtl\nusemtl red\n") + triangle_obj,
                        srv.editor_token());
  ASSERT_EQ(r.status, 201) << error_message_of(r);
  EXPECT_TRUE(r.body.as_object().at("warnings").as_array().empty()) << json::serialize(r.body);
}

TEST(Api, BrokenObjIs422NamingTheLineAndNothingIsStored) {
  tiny_site site;
  test_server srv(site);
  const auto r = upload(srv.port(), "bad.obj", "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 0 1 2\n", srv.editor_token());
  EXPECT_EQ(r.status, 422);
  EXPECT_EQ(error_code_of(r), "asset_error");
  const std::string message = error_message_of(r);
  EXPECT_NE(message.find("bad.obj"), std::string::npos) << message;
  EXPECT_NE(message.find("line 4"), std::string::npos) << message;
  EXPECT_TRUE(uploads_empty(site));
}

TEST(Api, BadNamesAre400AndNothingIsStored) {
  tiny_site site;
  test_server srv(site);
  for (const std::string& name :
       std::vector<std::string>{"../x.obj", "..%2fx.obj", "%2Fetc%2Fx.obj", "/etc/x.obj", "a/b.obj",
                                "a%2fb.obj", "x%00.obj", "x.obj%00", std::string(101 - 4, 'a') + ".obj",
                                "x.txt", "x", ".x.obj", "", "a%20b.obj", "a\\b.obj", "%zz"}) {
    const auto r = upload(srv.port(), name, triangle_obj, srv.editor_token());
    EXPECT_EQ(r.status, 400) << name;
    EXPECT_EQ(error_code_of(r), "invalid_argument") << name;
  }
  EXPECT_EQ(upload(srv.port(), std::string(100 - 4, 'a') + ".obj", triangle_obj, srv.editor_token()).status,
            201);
  EXPECT_EQ(std::distance(fs::directory_iterator(uploads(site)), fs::directory_iterator()), 1);
  EXPECT_FALSE(fs::exists(site.levels() / "x.obj"));
  EXPECT_FALSE(fs::exists(site.dir.path() / "x.obj"));
}

TEST(Api, UploadNeedsTheEditorToken) {
  tiny_site site;
  test_server srv(site);
  const auto viewer = upload(srv.port(), "tri.obj", triangle_obj, srv.viewer_token());
  EXPECT_EQ(viewer.status, 403);
  EXPECT_EQ(error_code_of(viewer), "forbidden");
  const auto none = upload(srv.port(), "tri.obj", triangle_obj, "");
  EXPECT_EQ(none.status, 401);
  EXPECT_EQ(error_code_of(none), "unauthorized");
  const auto wrong = upload(srv.port(), "tri.obj", triangle_obj, srv.editor_token() + "x");
  EXPECT_EQ(wrong.status, 401);
  EXPECT_TRUE(uploads_empty(site));
}

TEST(Api, UploadOverTheLimitIs413) {
  tiny_site site;
  test_server srv(site);
  // Declared too large: refused from the header, before any body is sent.
  const auto declared = send_raw(
      srv.port(),
      "POST /api/assets?name=big.obj HTTP/1.1\r\nHost: x\r\nAuthorization: Bearer " + srv.editor_token() +
          "\r\nContent-Length: " + std::to_string(level::default_max_upload_bytes + 1) + "\r\n",
      "");
  EXPECT_EQ(declared.status, 413);
  EXPECT_EQ(error_code_of(declared), "too_large");
  EXPECT_TRUE(uploads_empty(site));
  // Other routes keep the small limit.
  EXPECT_EQ(
      send_raw(srv.port(), "POST /api/levels HTTP/1.1\r\nHost: x\r\nContent-Length: 2000000\r\n", "").status,
      413);
}

TEST(Api, PngUploadValidAndBroken) {
  tiny_site site;
  test_server srv(site);
  const auto good = upload(srv.port(), "dot.png", png_bytes(), srv.editor_token());
  ASSERT_EQ(good.status, 201) << error_message_of(good);
  EXPECT_EQ(good.body.as_object().at("asset"), "assets/uploads/dot.png");
  const auto listed = json::parse(http_call(srv.port(), "GET", "/api/assets", "", srv.editor_token()).body);
  EXPECT_EQ(listed.as_object().at("textures"), json::parse(R"(["assets/uploads/dot.png"])"));

  std::string broken = png_bytes();
  broken.resize(broken.size() / 2);
  const auto bad = upload(srv.port(), "bad.png", broken, srv.editor_token());
  EXPECT_EQ(bad.status, 422);
  EXPECT_EQ(error_code_of(bad), "asset_error");
  EXPECT_NE(error_message_of(bad).find("bad.png"), std::string::npos) << error_message_of(bad);
  EXPECT_FALSE(fs::exists(uploads(site) / "bad.png"));
}

TEST(Api, MtlUploadMustBeText) {
  tiny_site site;
  test_server srv(site);
  const auto bad =
      upload(srv.port(), "bin.mtl", std::string("newmtl a\nKd 1 1 1\n\x01\x02", 20), srv.editor_token());
  EXPECT_EQ(bad.status, 422);
  EXPECT_NE(error_message_of(bad).find("bin.mtl:3:"), std::string::npos) << error_message_of(bad);
  const auto odd = upload(srv.port(), "odd.mtl", "newmtl a\nwhatever 1\n", srv.editor_token());
  EXPECT_EQ(odd.status, 201);
  EXPECT_EQ(odd.body.as_object().at("warnings").as_array().size(), 1u);
}

TEST(AssetUpload, NameRules) {
  EXPECT_FALSE(level::check_upload_name("house-1_v2.obj"));
  EXPECT_FALSE(level::check_upload_name("a.mtl"));
  EXPECT_FALSE(level::check_upload_name("a.b.png"));
  EXPECT_TRUE(level::check_upload_name(".obj"));
  EXPECT_TRUE(level::check_upload_name("a.obj/"));
  EXPECT_TRUE(level::check_upload_name(std::string_view("a\0.obj", 6)));
  EXPECT_FALSE(level::check_upload_name("a.jpg"));
  EXPECT_TRUE(level::check_upload_name("a.gif"));
}

}  // namespace
}  // namespace roomcast::server
