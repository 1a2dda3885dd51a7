// HTTPS and WSS on the server's port: a client over TLS joins, walks and
// edits; bad certificate files are refused at start naming the file; plain
// HTTP to the TLS port is answered, not left hanging. The certificates come
// from a CA made for each test with the openssl command line.
#include <signal.h>

#include <gtest/gtest.h>

#include <filesystem>
#include <thread>

#include <boost/asio/connect.hpp>
#include <boost/asio/read.hpp>
#include <boost/asio/ssl/host_name_verification.hpp>
#include <boost/asio/write.hpp>
#include <boost/beast/http.hpp>
#include <boost/json.hpp>

#include "server/stream/frame_header.hpp"
#include "tests/e2e/child_server.hpp"
#include "tests/e2e/server_test_support.hpp"
#include "tests/e2e/test_ca.hpp"

namespace roomcast::server {
namespace {

namespace asio = boost::asio;
namespace beast = boost::beast;
namespace http = beast::http;
namespace json = boost::json;
using namespace std::chrono_literals;
using test::test_ca;
using test::test_server;
using test::tiny_site;
using test::ws_client;

std::string text(const json::object& o, std::string_view key) {
  const json::value* v = o.if_contains(key);
  return v && v->is_string() ? std::string(v->as_string()) : std::string();
}

std::function<void(server_options&)> with_tls(const test_ca::issued& files) {
  return [files](server_options& o) {
    o.tls_cert = files.cert;
    o.tls_key = files.key;
  };
}

// The message server::start gives for these options.
std::string start_error(const tiny_site& site, const std::function<void(server_options&)>& adjust) {
  try {
    test_server srv(site, adjust);
  } catch (const std::exception& e) {
    return e.what();
  }
  return "started";
}

// Sends `request` as it is over plain TCP and reads until the server closes;
// the stream's timeout turns a server that would hang into a failed read.
std::string raw_exchange(std::uint16_t port, const std::string& request) {
  asio::io_context ioc;
  beast::tcp_stream s(ioc);
  s.connect({asio::ip::make_address("127.0.0.1"), port});
  s.expires_after(test::long_wait);
  asio::write(s, asio::buffer(request));
  std::string reply;
  beast::error_code ec;
  char buf[4096];
  for (;;) {
    const std::size_t n = s.read_some(asio::buffer(buf), ec);
    reply.append(buf, n);
    if (ec) break;
  }
  EXPECT_NE(ec, beast::error::timeout) << "the server left the connection hanging";
  return reply;
}

TEST(Tls, AWssClientJoinsWalksAndEdits) {
  test_ca ca;
  tiny_site site;
  test_server srv(site, with_tls(ca.issue("server")));
  ws_client c(srv.port(), test::tls_client{ca.ca_file(), "localhost"});
  auto w = c.join(srv.editor_token());
  ASSERT_TRUE(w);
  const std::string id = text(*w, "client_id");
  auto first = c.next_frame();
  ASSERT_TRUE(first);
  EXPECT_GT(first->image.size(), 100u);
  c.ack(first->header.frame);

  // Walk forward until the presence shows the camera moved, acking frames.
  c.send(R"({"type":"key","code":"KeyW","down":true,"seq":1})");
  double z = 3;
  int frames = 0;
  const auto deadline = std::chrono::steady_clock::now() + test::long_wait;
  while (z > 2.5 && std::chrono::steady_clock::now() < deadline) {
    auto m = c.next();
    ASSERT_TRUE(m) << "the connection ended while walking";
    if (m->binary) {
      auto h = read_frame_header({reinterpret_cast<const std::uint8_t*>(m->data.data()), m->data.size()});
      ASSERT_TRUE(h);
      c.ack(h->frame);
      ++frames;
      continue;
    }
    const json::object o = json::parse(m->data).as_object();
    if (text(o, "type") != "presence") continue;
    for (const json::value& p : o.at("participants").as_array())
      if (p.as_object().at("id").as_string() == id)
        z = p.as_object().at("camera").as_object().at("position").as_array()[2].to_number<double>();
  }
  c.send(R"({"type":"key","code":"KeyW","down":false,"seq":2})");
  EXPECT_LE(z, 2.5);
  EXPECT_GT(frames, 0);

  c.send(R"({"type":"edit","seq":12,"op":"remove_model","id":"m1"})");
  auto applied = c.next_of_type("applied");
  ASSERT_TRUE(applied);
  EXPECT_EQ(applied->at("re").to_number<int>(), 12);
}

TEST(Tls, AClientThatDoesNotTrustTheCertificateCannotConnect) {
  test_ca ca, other;
  tiny_site site;
  test_server srv(site, with_tls(ca.issue("server")));
  EXPECT_THROW(ws_client(srv.port(), test::tls_client{other.ca_file(), "localhost"}), std::exception);
  // The server goes on serving those who do trust it.
  ws_client c(srv.port(), test::tls_client{ca.ca_file(), "roomcast.test"});
  EXPECT_TRUE(c.join(srv.editor_token()));
}

TEST(Tls, BadCertificateFilesAreRefusedAtStartNamingTheFile) {
  test_ca ca;
  tiny_site site;
  const auto good = ca.issue("good"), expired = ca.issue("expired", -1), other = ca.issue("other");
  const std::string e1 = start_error(site, with_tls(expired));
  EXPECT_NE(e1.find("--tls-cert " + expired.cert.string()), std::string::npos) << e1;
  EXPECT_NE(e1.find(": the certificate expired on "), std::string::npos) << e1;

  const std::string e2 = start_error(site, with_tls({good.cert, other.key}));
  EXPECT_NE(e2.find("--tls-key " + other.key.string()), std::string::npos) << e2;
  EXPECT_NE(e2.find("is not the key of the certificate"), std::string::npos) << e2;

  const auto missing = ca.dir() / "missing.pem";
  const std::string e3 = start_error(site, with_tls({missing, good.key}));
  EXPECT_NE(e3.find("--tls-cert " + missing.string() + ": cannot open"), std::string::npos) << e3;

  // A key where the certificate should be, and no key at all.
  const std::string e4 = start_error(site, with_tls({good.key, good.key}));
  EXPECT_NE(e4.find("--tls-cert " + good.key.string() + ": holds no PEM certificate"), std::string::npos)
      << e4;
  const std::string e5 = start_error(site, with_tls({good.cert, good.cert}));
  EXPECT_NE(e5.find("--tls-key " + good.cert.string() + ": holds no PEM private key"), std::string::npos)
      << e5;

  const std::string e6 = start_error(site, [&](server_options& o) { o.tls_cert = good.cert; });
  EXPECT_NE(e6.find("--tls-cert needs --tls-key"), std::string::npos) << e6;
}

TEST(Tls, PlainHttpToTheTlsPortIsRedirectedOrRefusedAndClosed) {
  test_ca ca;
  tiny_site site;
  test_server srv(site, with_tls(ca.issue("server")));
  const std::string port = std::to_string(srv.port());

  const std::string get =
      raw_exchange(srv.port(), "GET /?session=lobby HTTP/1.1\r\nHost: roomcast.test:" + port + "\r\n\r\n");
  EXPECT_TRUE(get.starts_with("HTTP/1.1 307")) << get;
  EXPECT_NE(get.find("Location: https://roomcast.test:" + port + "/?session=lobby\r\n"), std::string::npos)
      << get;

  const std::string upgrade =
      raw_exchange(srv.port(), "GET /ws HTTP/1.1\r\nHost: 127.0.0.1:" + port +
                                   "\r\nUpgrade: websocket\r\nConnection: Upgrade\r\nSec-WebSocket-Key: "
                                   "dGhlIHNhbXBsZSBub25jZQ==\r\nSec-WebSocket-Version: 13\r\n\r\n");
  EXPECT_TRUE(upgrade.starts_with("HTTP/1.1 400")) << upgrade;
  EXPECT_NE(upgrade.find("this port speaks HTTPS only"), std::string::npos) << upgrade;
  EXPECT_NE(upgrade.find("wss://"), std::string::npos) << upgrade;

  const std::string post = raw_exchange(
      srv.port(), "POST /api/sessions HTTP/1.1\r\nHost: 127.0.0.1\r\nContent-Length: 2\r\n\r\n{}");
  EXPECT_TRUE(post.starts_with("HTTP/1.1 400")) << post;
  const std::string junk = raw_exchange(srv.port(), "hello\r\n\r\n");
  EXPECT_TRUE(junk.starts_with("HTTP/1.1 400")) << junk;
}

TEST(Tls, AnswersOverHttpsCarryHsts) {
  test_ca ca;
  tiny_site site;
  test_server srv(site, with_tls(ca.issue("server")));
  asio::io_context ioc;
  auto stream = test::connect_stream(ioc, srv.port(), test::tls_client{ca.ca_file(), "localhost"});
  http::request<http::empty_body> req{http::verb::get, "/?session=lobby", 11};
  req.set(http::field::host, "localhost");
  req.keep_alive(false);
  http::write(stream, req);
  beast::flat_buffer buffer;
  http::response<http::string_body> res;
  http::read(stream, buffer, res);
  EXPECT_EQ(res.result_int(), 200u);
  EXPECT_EQ(res["Strict-Transport-Security"], "max-age=31536000");
  EXPECT_EQ(res["X-Content-Type-Options"], "nosniff");
  EXPECT_EQ(res["Referrer-Policy"], "no-referrer");
}

// A client of `ca` connects, or throws; the welcome it got.
bool joins(std::uint16_t port, const test_ca& ca, const std::string& token) {
  ws_client c(port, test::tls_client{ca.ca_file(), "localhost"});
  return bool(c.join(token));
}

TEST(Tls, SighupReadsTheFilesAgainAndDropsNobody) {
  test_ca first, second;
  tiny_site site;
  const auto cert = first.issue("server");
  test::temp_dir state;
  test::child_server::options o;
  o.levels = site.levels();
  o.state = state.path() / "state";
  o.extra_args = {"--tls-cert", cert.cert.string(), "--tls-key", cert.key.string()};
  test::child_server srv(o);
  ws_client open(srv.port(), test::tls_client{first.ca_file(), "localhost"});
  ASSERT_TRUE(open.join(srv.editor_token()));

  // A renewed certificate, from another CA, over the same files.
  const auto renewed = second.issue("renewed");
  std::filesystem::copy_file(renewed.cert, cert.cert, std::filesystem::copy_options::overwrite_existing);
  std::filesystem::copy_file(renewed.key, cert.key, std::filesystem::copy_options::overwrite_existing);
  srv.signal(SIGHUP);
  // New connections get the new certificate once the server has read it.
  bool renewed_seen = false;
  for (int i = 0; i < 200 && !renewed_seen; ++i) {
    try {
      renewed_seen = joins(srv.port(), second, srv.editor_token());
    } catch (const std::exception&) {
      std::this_thread::sleep_for(std::chrono::milliseconds(50));
    }
  }
  EXPECT_TRUE(renewed_seen) << srv.log();
  EXPECT_THROW(joins(srv.port(), first, srv.editor_token()), std::exception);

  // Bad files on the next SIGHUP: the server says so and keeps the last good ones.
  test::temp_dir bad;
  std::filesystem::copy_file(bad.write("empty.pem", ""), cert.cert,
                             std::filesystem::copy_options::overwrite_existing);
  srv.signal(SIGHUP);
  for (int i = 0; i < 200 && srv.log().find("SIGHUP: --tls-cert") == std::string::npos; ++i)
    std::this_thread::sleep_for(std::chrono::milliseconds(50));
  EXPECT_NE(srv.log().find("SIGHUP: --tls-cert " + cert.cert.string() + ": holds no PEM certificate"),
            std::string::npos)
      << srv.log();
  EXPECT_TRUE(joins(srv.port(), second, srv.editor_token()));

  // The connection from before the reloads goes on.
  open.send(R"({"type":"edit","seq":3,"op":"remove_model","id":"m1"})");
  auto applied = open.next_of_type("applied");
  ASSERT_TRUE(applied);
  EXPECT_EQ(applied->at("re").to_number<int>(), 3);
}

}  // namespace
}  // namespace roomcast::server
