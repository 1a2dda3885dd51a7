#pragma once

#include <cstdint>
#include <filesystem>
#include <functional>
#include <optional>
#include <string>

#include <boost/beast/http/message.hpp>
#include <boost/beast/http/message_generator.hpp>
#include <boost/beast/http/string_body.hpp>

#include "level/asset_upload.hpp"
#include "renderer/obj_loader.hpp"
#include "server/session/tokens.hpp"

namespace roomcast::server {

// The JSON API under /api/ (docs/http-api.md):
//   GET  /api/levels             200 {"levels":[{"name","file"},...]}
//   GET  /api/assets             200 {"models":[...],"textures":[...]}
//        both: Authorization: Bearer <a session's token or the admin token>, else 401
//   POST /api/assets?name=<file> body: the file's bytes; Authorization: Bearer <editor token>
//        201 {"asset":"assets/uploads/<file>","warnings":[...]}
//        400 invalid_argument (name), 401 unauthorized, 403 forbidden (a viewer, or the
//        uploads folder leads out of the levels folder), 409 conflict (exists),
//        413 too_large (over max_upload_bytes), 422 asset_error (does not load)
//   PUT  /api/assets?name=<file> the same, replacing an uploaded file: 200, or 404 not_found (none)
//   DELETE /api/assets?name=<file> the editor token: 200 {"deleted":"assets/uploads/<file>"},
//        404 not_found, 409 conflict (a running session's level uses it, named)
//   GET  /api/assets/thumbnail?path=<asset> a session's token: 200 image/png (128x128, ETag),
//        400 invalid_argument (path), 404 not_found, 422 asset_error (does not load), 503 unavailable (busy)
//   GET  /api/sessions           Authorization: Bearer <admin token>
//        200 {"sessions":[{"session","node","level","participants","editor_link","viewer_link"},...]}
//   POST /api/sessions[?session=<name>] body {"level":..., "session": optional}; the admin
//        token; the query and the body may both name the session if they agree
//        201 {"session","node","level","editor_link","viewer_link"}
//        400 invalid_argument, 401, 403 (a session's token), 404 not_found (level), 409 conflict
//        (name) or full (--max-sessions), 422 too_large (over --max-level-triangles) or asset_error
// Errors are {"error":{"code":..,"message":..}}; other paths 404, other methods 405.
struct net_state;
struct api_context {
  std::filesystem::path levels_root;  // canonical
  net_state* state = nullptr;         // tokens and sessions
  std::uint64_t max_upload_bytes = level::default_max_upload_bytes;
  render::obj_limits obj_limits;  // what an uploaded OBJ may hold
  // What session links start with ("https://host:port", see link_base); empty: relative.
  std::string link_base;
  bool https = false;  // the client sees this request over HTTPS: answers carry HSTS
};

using http_request_header = boost::beast::http::request_header<>;

bool is_api_target(std::string_view target);
// Whether answering `req` waits on Redis in fleet mode (the session
// listing, a new session): it is answered off the I/O threads.
bool waits_on_fleet(const http_request_header& req);

// True for POST and PUT /api/assets, the routes whose body may be large.
bool is_upload_request(const http_request_header& req);

// The body limit for a request, decided from its header: api.max_upload_bytes
// for an upload, else default_limit.
std::uint64_t body_limit_for(const http_request_header& req, const api_context& api,
                             std::uint64_t default_limit);

// An answer decided by the header alone (a missing or wrong token, a declared
// size over the limit), so a large body is not read only to be refused; none
// when the body should be read. Bodies of at most `small` bytes are read anyway
// (and refused after), since closing with unread bytes resets the connection
// and may lose the answer. An answer here closes the connection.
std::optional<boost::beast::http::message_generator> answer_before_body(const http_request_header& req,
                                                                        const api_context& api,
                                                                        std::uint64_t small);

// A JSON error answer, e.g. for a body that went over the limit while it was read.
boost::beast::http::message_generator api_error(const http_request_header& req, const api_context& api,
                                                boost::beast::http::status status, std::string_view code,
                                                std::string_view message);

// GET and HEAD /api/assets/thumbnail?path=<asset>: answered through
// answer_thumbnail, since the picture may have to be rendered first.
bool is_thumbnail_request(const http_request_header& req);
// Checks the token and the path, then has the thumbnail made (or taken from
// those kept) and calls `send` with the answer: at once on the caller's
// thread, or later on the thumbnail thread (post to your strand there).
void answer_thumbnail(boost::beast::http::request<boost::beast::http::string_body>&& req,
                      const api_context& api,
                      std::function<void(boost::beast::http::message_generator)> send);

// Answers a request whose target is_api_target.
boost::beast::http::message_generator handle_api_request(
    boost::beast::http::request<boost::beast::http::string_body>&& req, const api_context& api);

}  // namespace roomcast::server
