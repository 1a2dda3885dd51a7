// nginx in front of roomcast, as docs/deploy.md configures it: nginx
// terminates TLS and passes HTTP and the WebSocket upgrade to roomcast on
// loopback; roomcast trusts its forwarded headers.
#include <unistd.h>

#include <gtest/gtest.h>

#include <thread>

#include <boost/asio/ip/tcp.hpp>
#include <boost/beast/http.hpp>
#include <boost/json.hpp>

#include "tests/e2e/nginx_process.hpp"
#include "tests/e2e/server_test_support.hpp"
#include "tests/e2e/test_ca.hpp"

namespace roomcast::server {
namespace {

namespace json = boost::json;
namespace asio = boost::asio;
namespace beast = boost::beast;
namespace http = beast::http;

std::string nginx_conf(const std::filesystem::path& dir, const test::test_ca::issued& cert,
                       std::uint16_t listen, std::uint16_t upstream) {
  const std::string d = dir.string();
  return std::string(::geteuid() == 0 ? "user root;\n" : "") + "daemon off;\nworker_processes 1;\npid " + d +
         "/nginx.pid;\nerror_log " + d + "/error.log;\nevents { worker_connections 64; }\nhttp {\n" +
         "  access_log off;\n  client_body_temp_path " + d + "/body;\n  proxy_temp_path " + d +
         "/proxy;\n  fastcgi_temp_path " + d + "/fastcgi;\n  uwsgi_temp_path " + d + "/uwsgi;\n" +
         "  scgi_temp_path " + d + "/scgi;\n" +
         "  map $http_upgrade $connection_upgrade { default upgrade; '' close; }\n" +
         "  server {\n    listen 127.0.0.1:" + std::to_string(listen) + " ssl;\n" + "    ssl_certificate " +
         cert.cert.string() + ";\n    ssl_certificate_key " + cert.key.string() +
         ";\n    ssl_protocols TLSv1.2 TLSv1.3;\n    location / {\n" +
         "      proxy_pass http://127.0.0.1:" + std::to_string(upstream) + ";\n" +
         "      proxy_http_version 1.1;\n      proxy_set_header Upgrade $http_upgrade;\n" +
         "      proxy_set_header Connection $connection_upgrade;\n      proxy_set_header Host $host;\n" +
         "      proxy_set_header X-Forwarded-Host $http_host;\n" +
         "      proxy_set_header X-Forwarded-Proto $scheme;\n      proxy_buffering off;\n" +
         "      proxy_read_timeout 1h;\n    }\n  }\n}\n";
}

// POST /api/sessions through the proxy, over TLS; the answer's body.
std::string make_session(std::uint16_t port, const test::tls_client& tls, const std::string& admin) {
  asio::io_context ioc;
  auto stream = test::connect_stream(ioc, port, tls);
  http::request<http::string_body> req{http::verb::post, "/api/sessions", 11};
  req.set(http::field::host, tls.host + ":" + std::to_string(port));
  req.set(http::field::authorization, "Bearer " + admin);
  req.body() = R"({"level":"default"})";
  req.keep_alive(false);
  req.prepare_payload();
  http::write(stream, req);
  beast::flat_buffer buffer;
  http::response<http::string_body> res;
  http::read(stream, buffer, res);
  return res.body();
}

TEST(Proxy, NginxTerminatesTlsInFrontOfRoomcast) {
  if (!test::have_nginx()) GTEST_SKIP() << "nginx is not installed";
  test::test_ca ca;
  test::tiny_site site;
  test::test_server srv(site, [](server_options& o) { o.trusted_proxies = {"127.0.0.1"}; });
  const std::uint16_t port = test::free_port();
  test::nginx_process nginx(ca.dir(), nginx_conf(ca.dir(), ca.issue("proxy"), port, srv.port()));
  const test::tls_client tls{ca.ca_file(), "localhost"};

  // nginx takes a moment to listen: retry the first connection.
  std::unique_ptr<test::ws_client> c;
  for (int i = 0; i < 200 && !c; ++i) {
    try {
      c = std::make_unique<test::ws_client>(port, tls);
    } catch (const std::exception&) {
      std::this_thread::sleep_for(std::chrono::milliseconds(50));
    }
  }
  ASSERT_TRUE(c) << "no WSS connection through nginx on port " << port;
  ASSERT_TRUE(c->join(srv.editor_token()));
  auto frame = c->next_frame();
  ASSERT_TRUE(frame);
  c->ack(frame->header.frame);
  c->send(R"({"type":"edit","seq":5,"op":"remove_model","id":"m1"})");
  auto applied = c->next_of_type("applied");
  ASSERT_TRUE(applied);
  EXPECT_EQ(applied->at("re").to_number<int>(), 5);

  // Links name the address the browser used, from nginx's forwarded headers.
  const json::value made = json::parse(make_session(port, tls, srv.admin_token()));
  const std::string link(made.as_object().at("editor_link").as_string());
  EXPECT_TRUE(link.starts_with("https://localhost:" + std::to_string(port) + "/?session=default#token="))
      << link;
}

}  // namespace
}  // namespace roomcast::server
