#include "server/net/http_handler.hpp"

#include <string>

#include <boost/beast/http/empty_body.hpp>
#include <boost/beast/http/file_body.hpp>
#include <boost/beast/version.hpp>

#include "server/net/boost_names.hpp"
#include "server/net/net_state.hpp"
#include "server/net/security_headers.hpp"
#include "server/net/static_files.hpp"

namespace roomcast::server {
namespace {

constexpr const char* server_name = "roomcast";

using request = http::request<http::string_body>;

http::message_generator text_response(const request& req, bool https, http::status status, std::string body,
                                      std::string_view content_type = "text/plain; charset=utf-8") {
  http::response<http::string_body> res{status, req.version()};
  res.set(http::field::server, server_name);
  add_security_headers(res, https, false);
  res.set(http::field::content_type, content_type);
  res.set(http::field::cache_control, "no-store");
  res.keep_alive(req.keep_alive());
  if (status == http::status::method_not_allowed) res.set(http::field::allow, "GET, HEAD");
  if (status == http::status::upgrade_required) res.set(http::field::upgrade, "websocket");
  const std::size_t size = body.size();
  if (req.method() != http::verb::head) res.body() = std::move(body);
  res.content_length(size);
  return res;
}

http::message_generator file_response(const request& req, bool https, const std::filesystem::path& file) {
  beast::error_code ec;
  http::file_body::value_type body;
  body.open(file.c_str(), beast::file_mode::scan, ec);
  if (ec) return text_response(req, https, http::status::not_found, "not found\n");
  const auto size = body.size();
  const bool page = mime_type(file).starts_with("text/html");
  if (req.method() == http::verb::head) {
    http::response<http::empty_body> res{http::status::ok, req.version()};
    res.set(http::field::server, server_name);
    res.set(http::field::content_type, mime_type(file));
    add_security_headers(res, https, page);
    res.content_length(size);
    res.keep_alive(req.keep_alive());
    return res;
  }
  http::response<http::file_body> res{std::piecewise_construct, std::make_tuple(std::move(body)),
                                      std::make_tuple(http::status::ok, req.version())};
  res.set(http::field::server, server_name);
  res.set(http::field::content_type, mime_type(file));
  add_security_headers(res, https, page);
  res.content_length(size);
  res.keep_alive(req.keep_alive());
  return res;
}

// The metrics, and in fleet mode which sessions this node owns.
std::string metrics_text(const metrics& stats, const api_context& api) {
  std::string out = stats.exposition();
  if (!api.state) return out;
  std::string owners, presence;
  for (const auto& s : api.state->shared.sessions()) {
    const auto info = s->info();
    if (!info.fleet) continue;
    const std::string label = "{session=\"" + s->name() + "\"} ";
    owners.append("roomcast_session_owner").append(label).append(info.owner ? "1\n" : "0\n");
    presence.append("roomcast_fleet_presence_messages_total")
        .append(label)
        .append(std::to_string(s->fleet_presence_messages()))
        .append("\n");
  }
  if (owners.empty()) return out;
  out.append("# HELP roomcast_session_owner Whether this node owns the session (fleet mode).\n");
  out.append("# TYPE roomcast_session_owner gauge\n").append(owners);
  out.append(
      "# HELP roomcast_fleet_presence_messages_total Presence messages of other nodes read for the session "
      "(fleet mode).\n");
  out.append("# TYPE roomcast_fleet_presence_messages_total counter\n").append(presence);
  return out;
}

}  // namespace

http::message_generator handle_http_request(request&& req, const std::filesystem::path& web_root,
                                            const metrics& stats, const api_context& api) {
  // The API answers its own methods (POST for uploads) and errors, in JSON.
  if (is_api_target(req.target())) return handle_api_request(std::move(req), api);
  if (req.method() != http::verb::get && req.method() != http::verb::head)
    return text_response(req, api.https, http::status::method_not_allowed, "method not allowed\n");
  const std::string_view target = req.target();
  const std::string_view path = target.substr(0, target.find_first_of("?#"));
  if (path == "/healthz") return text_response(req, api.https, http::status::ok, "ok");
  if (path == "/metrics")
    return text_response(req, api.https, http::status::ok, metrics_text(stats, api),
                         "text/plain; version=0.0.4; charset=utf-8");
  if (path == "/ws") return text_response(req, api.https, http::status::upgrade_required, "WebSocket only\n");
  const auto file = resolve_static_file(web_root, target);
  if (!file) return text_response(req, api.https, http::status::not_found, "not found\n");
  return file_response(req, api.https, *file);
}

}  // namespace roomcast::server
