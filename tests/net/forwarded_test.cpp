#include "server/net/forwarded.hpp"

#include <gtest/gtest.h>

namespace roomcast::server {
namespace {

namespace http = boost::beast::http;

http::request_header<> request(const std::string& host, const std::string& proto = {},
                               const std::string& forwarded_host = {}) {
  http::request_header<> req;
  if (!host.empty()) req.set(http::field::host, host);
  if (!proto.empty()) req.set("X-Forwarded-Proto", proto);
  if (!forwarded_host.empty()) req.set("X-Forwarded-Host", forwarded_host);
  return req;
}

TEST(Forwarded, LinksNameTheHostTheRequestCameToOverItsOwnScheme) {
  const auto o = origin_of(request("roomcast.test:8443"), true, false);
  EXPECT_EQ(link_base(o, ""), "https://roomcast.test:8443");
  EXPECT_EQ(link_base(origin_of(request("10.0.0.5:8080"), false, false), ""), "http://10.0.0.5:8080");
  // No Host (HTTP/1.0), or one that could break out of the link: relative links.
  EXPECT_EQ(link_base(origin_of(request(""), false, false), ""), "");
  EXPECT_EQ(link_base(origin_of(request("evil/path"), false, false), ""), "");
  EXPECT_EQ(link_base(origin_of(request("a b"), false, false), ""), "");
}

TEST(Forwarded, ThePublicUrlWinsOverEverything) {
  EXPECT_EQ(link_base(origin_of(request("127.0.0.1:8080"), false, true), "https://levels.example.org"),
            "https://levels.example.org");
}

TEST(Forwarded, ForwardedHeadersCountOnlyFromATrustedProxy) {
  const auto req = request("127.0.0.1:8080", "https", "levels.example.org, proxy.internal");
  EXPECT_EQ(link_base(origin_of(req, false, true), ""), "https://levels.example.org");
  EXPECT_EQ(link_base(origin_of(req, false, false), ""), "http://127.0.0.1:8080");
  // A scheme other than http or https is ignored.
  EXPECT_EQ(link_base(origin_of(request("h:1", "gopher"), false, true), ""), "http://h:1");
}

TEST(Forwarded, PublicUrlIsNormalizedOrRefusedWithAReason) {
  EXPECT_EQ(*normalize_public_url("HTTPS://Levels.Example.org/"), "https://levels.example.org");
  EXPECT_EQ(*normalize_public_url("https://levels.example.org:443"), "https://levels.example.org");
  EXPECT_EQ(*normalize_public_url("http://192.168.1.20:8080"), "http://192.168.1.20:8080");
  EXPECT_EQ(*normalize_public_url("https://192.168.1.20:8443"), "https://192.168.1.20:8443");
  for (const char* bad :
       {"levels.example.org", "ftp://x", "https://", "https://x/roomcast", "https://u@x", "https://x?a=1"}) {
    const auto r = normalize_public_url(bad);
    ASSERT_FALSE(r) << bad;
    EXPECT_TRUE(r.message().starts_with(std::string("--public-url ") + bad + ": ")) << r.message();
  }
}

}  // namespace
}  // namespace roomcast::server
