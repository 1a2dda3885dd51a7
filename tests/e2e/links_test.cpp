// Where links point: --public-url everywhere when given; else the address
// each request came to, and never 0.0.0.0 in what the server prints.
#include <gtest/gtest.h>

#include <boost/asio/read.hpp>
#include <boost/asio/write.hpp>
#include <boost/beast/core/tcp_stream.hpp>
#include <boost/json.hpp>

#include "tests/e2e/server_test_support.hpp"

namespace roomcast::server {
namespace {

namespace asio = boost::asio;
namespace json = boost::json;
using test::test_server;
using test::tiny_site;
using test::ws_client;

std::string text(const json::value& o, std::string_view key) {
  const json::value* v = o.as_object().if_contains(key);
  return v && v->is_string() ? std::string(v->as_string()) : std::string();
}

// POST /api/sessions with these extra header lines; the answer's body.
std::string make_session(const test_server& srv, const std::string& headers) {
  const std::string body = R"({"level":"default"})";
  const std::string req = "POST /api/sessions HTTP/1.1\r\n" + headers + "Authorization: Bearer " +
                          srv.admin_token() + "\r\nContent-Length: " + std::to_string(body.size()) +
                          "\r\nConnection: close\r\n\r\n" + body;
  asio::io_context ioc;
  boost::beast::tcp_stream s(ioc);
  s.connect({asio::ip::make_address("127.0.0.1"), srv.port()});
  s.expires_after(test::long_wait);
  asio::write(s, asio::buffer(req));
  std::string reply;
  boost::system::error_code ec;
  asio::read(s, asio::dynamic_buffer(reply), ec);
  return reply.substr(reply.find("\r\n\r\n") + 4);
}

TEST(Links, WithoutAPublicUrlTheApiNamesTheHostTheRequestCameTo) {
  tiny_site site;
  test_server srv(site, [](server_options& o) { o.host = "0.0.0.0"; });
  const json::value made = json::parse(make_session(srv, "Host: roomcast.test:4433\r\n"));
  EXPECT_TRUE(text(made, "editor_link").starts_with("http://roomcast.test:4433/?session=default#token="))
      << made;
  // The welcome's links stay relative: the page makes them absolute with its own address.
  ws_client c(srv.port());
  auto w = c.join(srv.editor_token());
  ASSERT_TRUE(w);
  EXPECT_TRUE(text(w->at("links"), "editor").starts_with("/?session=lobby#token="));
  // What the server prints never names 0.0.0.0.
  EXPECT_EQ(srv.get().listen_url(), "http://0.0.0.0:" + std::to_string(srv.port()));
  EXPECT_EQ(srv.get().link(srv.editor_token()).find("0.0.0.0"), std::string::npos);
  EXPECT_TRUE(srv.get().link(srv.editor_token()).starts_with("http://" + srv.get().link_host() + ":"));
}

TEST(Links, APublicUrlNamesEveryLinkAndMayOpenSessions) {
  tiny_site site;
  test_server srv(site, [](server_options& o) { o.public_url = "https://Levels.Example.org/"; });
  const std::string base = "https://levels.example.org";
  EXPECT_EQ(srv.get().base_url(), base);
  EXPECT_TRUE(srv.get().link(srv.editor_token()).starts_with(base + "/?session=lobby#token="));
  const json::value made = json::parse(make_session(srv, "Host: 127.0.0.1\r\n"));
  EXPECT_TRUE(text(made, "editor_link").starts_with(base + "/?session=default#token=")) << made;
  EXPECT_TRUE(text(made, "viewer_link").starts_with(base + "/?session=default#token=")) << made;
  ws_client c(srv.port());
  auto w = c.join(srv.editor_token());
  ASSERT_TRUE(w);
  EXPECT_TRUE(text(w->at("links"), "editor").starts_with(base + "/?session=lobby#token="));
  EXPECT_TRUE(text(w->at("links"), "viewer").starts_with(base + "/?session=lobby#token="));
}

TEST(Links, ForwardedHeadersCountOnlyFromATrustedProxy) {
  tiny_site site;
  const std::string forwarded =
      "Host: 127.0.0.1\r\nX-Forwarded-Proto: https\r\nX-Forwarded-Host: levels.example.org\r\n";
  test_server untrusted(site);
  EXPECT_TRUE(
      text(json::parse(make_session(untrusted, forwarded)), "editor_link").starts_with("http://127.0.0.1/"));
  test_server trusted(site, [](server_options& o) { o.trusted_proxies = {"127.0.0.1"}; });
  EXPECT_TRUE(text(json::parse(make_session(trusted, forwarded)), "editor_link")
                  .starts_with("https://levels.example.org/"));
}

TEST(Links, BadNetworkOptionsAreRefusedNamingTheFlag) {
  tiny_site site;
  const auto error_of = [&](const std::function<void(server_options&)>& adjust) {
    try {
      test_server srv(site, adjust);
    } catch (const std::exception& e) {
      return std::string(e.what());
    }
    return std::string("started");
  };
  EXPECT_NE(error_of([](server_options& o) { o.public_url = "levels.example.org"; }).find("--public-url"),
            std::string::npos);
  EXPECT_NE(error_of([](server_options& o) { o.trusted_proxies = {"nginx"}; }).find("--trusted-proxy nginx"),
            std::string::npos);
}

}  // namespace
}  // namespace roomcast::server
