#include "server/net/api_handler.hpp"

#include <algorithm>
#include <cctype>
#include <string>
#include <variant>

#include <boost/beast/version.hpp>
#include <boost/json/array.hpp>
#include <boost/json/object.hpp>
#include <boost/json/parse.hpp>
#include <boost/json/serialize.hpp>

#include "level/asset_listing.hpp"
#include "level/asset_upload.hpp"
#include "level/level_files.hpp"
#include "server/net/boost_names.hpp"
#include "server/net/net_state.hpp"
#include "server/net/request_target.hpp"
#include "server/net/security_headers.hpp"
#include "server/session/thumbnails.hpp"

namespace roomcast::server {
namespace {

namespace json = boost::json;
using request = http::request<http::string_body>;

http::message_generator json_response(const http_request_header& req, const api_context& api,
                                      http::status status, const json::value& body, bool keep_alive) {
  http::response<http::string_body> res{status, req.version()};
  res.set(http::field::server, "roomcast");
  add_security_headers(res, api.https, false);
  res.set(http::field::content_type, "application/json");
  res.set(http::field::cache_control, "no-store");
  if (status == http::status::unauthorized) res.set(http::field::www_authenticate, "Bearer");
  std::string text = json::serialize(body);
  const std::size_t size = text.size();
  if (req.method() != http::verb::head) res.body() = std::move(text);
  res.content_length(size);
  res.keep_alive(keep_alive);
  return res;
}

http::message_generator error_response(const http_request_header& req, const api_context& api,
                                       http::status status, std::string_view code, std::string_view message,
                                       bool keep_alive) {
  json::object body{{"error", json::object{{"code", code}, {"message", message}}}};
  return json_response(req, api, status, body, keep_alive);
}

std::string bearer_token(const http_request_header& req) {
  std::string_view auth = req[http::field::authorization];
  constexpr std::string_view scheme = "bearer ";
  if (auth.size() <= scheme.size()) return {};
  std::string head(auth.substr(0, scheme.size()));
  for (char& c : head) c = char(std::tolower(static_cast<unsigned char>(c)));
  return head == scheme ? std::string(auth.substr(scheme.size())) : std::string();
}

// Who may upload: a client showing the editor token of any session, or the
// admin token. Compared in constant time, as the WebSocket hello is.
std::optional<http::message_generator> check_editor(const http_request_header& req, const api_context& api,
                                                    bool keep_alive) {
  const std::string token = bearer_token(req);
  std::optional<participant_role> role;
  if (!token.empty() && api.state) {
    role = api.state->shared.role_in_any_session(token);
    if (tokens_equal(token, api.state->admin_token)) role = participant_role::editor;
  }
  if (!role)
    return error_response(req, api, http::status::unauthorized, "unauthorized",
                          "send the editor token as 'Authorization: Bearer <token>'", keep_alive);
  if (*role != participant_role::editor)
    return error_response(req, api, http::status::forbidden, "forbidden", "viewers may not upload",
                          keep_alive);
  return std::nullopt;
}

// Who may read the level and asset lists: anyone with one of a session's
// tokens (a viewer too), or the admin token; not a stranger who found the port.
std::optional<http::message_generator> check_participant(const request& req, const api_context& api) {
  const std::string token = bearer_token(req);
  if (!token.empty() && api.state &&
      (api.state->shared.role_in_any_session(token) || tokens_equal(token, api.state->admin_token)))
    return std::nullopt;
  return error_response(req, api, http::status::unauthorized, "unauthorized",
                        "send a session's token or the admin token as 'Authorization: Bearer <token>'",
                        req.keep_alive());
}

std::optional<http::message_generator> check_size(const http_request_header& req, const api_context& api,
                                                  std::uint64_t size, bool keep_alive) {
  if (size <= api.max_upload_bytes) return std::nullopt;
  return error_response(req, api, http::status::payload_too_large, "too_large",
                        "an upload is at most " + std::to_string(api.max_upload_bytes) +
                            " bytes (the server's --max-upload-bytes)",
                        keep_alive);
}

// Sessions are the admin's: a session's own tokens are refused with 403.
std::optional<http::message_generator> check_admin(const http_request_header& req, const api_context& api,
                                                   bool keep_alive) {
  const std::string token = bearer_token(req);
  if (!token.empty() && api.state && tokens_equal(token, api.state->admin_token)) return std::nullopt;
  if (!token.empty() && api.state && api.state->shared.role_in_any_session(token))
    return error_response(req, api, http::status::forbidden, "forbidden",
                          "only the admin token manages sessions", keep_alive);
  return error_response(req, api, http::status::unauthorized, "unauthorized",
                        "send the admin token as 'Authorization: Bearer <token>'", keep_alive);
}

json::object session_json(const level_session& s, const api_context& api) {
  const auto info = s.info();
  const auto& tokens = s.tokens();
  const std::string& link_base = api.link_base;
  json::array people;
  for (const auto& p : info.people)
    people.push_back(json::object{{"id", p.id}, {"name", p.name}, {"role", to_string(p.role)}});
  return json::object{{"session", s.name()},
                      {"node", api.state->shared.node_id},
                      {"level", info.level},
                      {"participants", info.participants},
                      {"people", std::move(people)},
                      {"editor_link", link_base + session_link(s.name(), tokens.editor())},
                      {"viewer_link", link_base + session_link(s.name(), tokens.viewer())}};
}

http::message_generator sessions_response(const request& req, const api_context& api) {
  const bool keep_alive = req.keep_alive();
  if (auto refused = check_admin(req, api, keep_alive)) return std::move(*refused);
  json::array list;
  if (!api.state->fleet_sessions) {
    for (const auto& s : api.state->shared.sessions()) list.push_back(session_json(*s, api));
    return json_response(req, api, http::status::ok, json::object{{"sessions", std::move(list)}}, keep_alive);
  }
  // Fleet mode: every session of the fleet; those open here with this node's figures.
  auto shared = api.state->fleet_sessions();
  if (!shared)
    return error_response(req, api, http::status::service_unavailable, "unavailable", shared.message(),
                          keep_alive);
  for (const auto& f : *shared) {
    json::object o;
    if (auto here = api.state->shared.find_session(f.name)) {
      o = session_json(*here, api);
    } else {
      o = json::object{{"session", f.name},
                       {"editor_link", api.link_base + session_link(f.name, f.editor_token)},
                       {"viewer_link", api.link_base + session_link(f.name, f.viewer_token)}};
    }
    o["owner"] = f.owner.empty() ? json::value(nullptr) : json::value(f.owner);
    list.push_back(std::move(o));
  }
  return json_response(req, api, http::status::ok, json::object{{"sessions", std::move(list)}}, keep_alive);
}

http::message_generator create_session_response(const request& req, const api_context& api) {
  const bool keep_alive = req.keep_alive();
  if (auto refused = check_admin(req, api, keep_alive)) return std::move(*refused);
  const auto bad = [&](const std::string& message) {
    return error_response(req, api, http::status::bad_request, "invalid_argument", message, keep_alive);
  };
  json::error_code ec;
  const json::value body = json::parse(req.body(), ec);
  if (ec || !body.is_object()) return bad("the body must be a JSON object: {\"level\":\"<name>\"}");
  const json::value* level = body.as_object().if_contains("level");
  if (!level || !level->is_string()) return bad("level: required: a level name or an OBJ asset");
  std::optional<std::string> name;
  if (const json::value* n = body.as_object().if_contains("session"); n && !n->is_null()) {
    if (!n->is_string()) return bad("session: must be a string");
    name = std::string(n->as_string());
  }
  // ?session=NAME lets a proxy hashing on the query place the session on the
  // node that will serve its clients (docs/scale-out.md).
  if (auto query = query_param(req.target(), "session")) {
    if (name && *name != *query)
      return bad("session: the query names \"" + *query + "\" and the body \"" + *name +
                 "\": name it once, or the same in both");
    name = std::move(query);
  }
  if (!api.state->create_session)
    return error_response(req, api, http::status::service_unavailable, "internal",
                          "sessions cannot be made here", keep_alive);
  auto made = api.state->create_session(std::string(level->as_string()), name);
  if (auto* refusal = std::get_if<session_refusal>(&made))
    return error_response(req, api, http::status(refusal->status), to_string(refusal->code), refusal->message,
                          keep_alive);
  json::object out = session_json(*std::get<std::shared_ptr<level_session>>(made), api);
  out.erase("participants");
  out.erase("people");
  return json_response(req, api, http::status::created, out, keep_alive);
}

http::message_generator levels_response(const request& req, const api_context& api) {
  if (auto refused = check_participant(req, api)) return std::move(*refused);
  json::array levels;
  for (const auto& l : level::list_levels(api.levels_root))
    levels.push_back(json::object{{"name", l.name}, {"file", l.file}});
  return json_response(req, api, http::status::ok, json::object{{"levels", std::move(levels)}},
                       req.keep_alive());
}

http::message_generator assets_response(const request& req, const api_context& api) {
  if (auto refused = check_participant(req, api)) return std::move(*refused);
  const level::asset_listing listing = level::list_assets(api.levels_root);
  json::array models(listing.models.begin(), listing.models.end());
  json::array textures(listing.textures.begin(), listing.textures.end());
  json::array textured(listing.textured_models.begin(), listing.textured_models.end());
  json::object images;
  for (const auto& [model, names] : listing.texture_images)
    images[model] = json::array(names.begin(), names.end());
  json::object bytes, triangles;
  for (const auto& [file, size] : listing.bytes) {
    bytes[file] = size;
    if (!api.state || !api.state->thumbs) continue;
    if (auto n = api.state->thumbs->triangles_of(api.levels_root / file)) triangles[file] = *n;
  }
  return json_response(req, api, http::status::ok,
                       json::object{{"models", std::move(models)},
                                    {"textures", std::move(textures)},
                                    {"textured", std::move(textured)},
                                    {"texture_images", std::move(images)},
                                    {"bytes", std::move(bytes)},
                                    {"triangles", std::move(triangles)}},
                       req.keep_alive());
}

http::message_generator upload_error(const request& req, const api_context& api,
                                     const level::upload_outcome& out, bool keep_alive);

http::message_generator upload_response(const request& req, const api_context& api) {
  const bool keep_alive = req.keep_alive();
  if (auto refused = check_editor(req, api, keep_alive)) return std::move(*refused);
  if (auto refused = check_size(req, api, req.body().size(), keep_alive)) return std::move(*refused);
  const auto name = query_param(req.target(), "name");
  if (!name)
    return error_response(req, api, http::status::bad_request, "invalid_argument",
                          "name the file in the query: /api/assets?name=<file name>", keep_alive);
  using status = level::upload_outcome::status;
  const bool replace = req.method() == http::verb::put;
  const level::upload_outcome out =
      replace ? level::replace_upload(api.levels_root, *name, req.body(), api.obj_limits)
              : level::store_upload(api.levels_root, *name, req.body(), api.obj_limits);
  if (out.result == status::stored) {
    if (replace && api.state && api.state->asset_changed)
      api.state->asset_changed(api.levels_root / out.asset);
    json::array warnings(out.warnings.begin(), out.warnings.end());
    return json_response(req, api, replace ? http::status::ok : http::status::created,
                         json::object{{"asset", out.asset}, {"warnings", std::move(warnings)}}, keep_alive);
  }
  return upload_error(req, api, out, keep_alive);
}

// What a session's level of this node that names `asset` is, for the
// refusal of its delete: "the level "lab" of the session "lobby"", and so on.
std::string users_of(const std::string& asset, const api_context& api) {
  std::string users;
  if (!api.state) return users;
  for (const auto& s : api.state->shared.sessions()) {
    const auto info = s->info();
    if (std::find(info.assets.begin(), info.assets.end(), asset) == info.assets.end()) continue;
    users += std::string(users.empty() ? "" : ", ") + "the level \"" + info.level + "\" of the session \"" +
             s->name() + "\"";
  }
  return users;
}

http::message_generator delete_response(const request& req, const api_context& api) {
  const bool keep_alive = req.keep_alive();
  if (auto refused = check_editor(req, api, keep_alive)) return std::move(*refused);
  const auto name = query_param(req.target(), "name");
  if (!name)
    return error_response(req, api, http::status::bad_request, "invalid_argument",
                          "name the file in the query: /api/assets?name=<file name>", keep_alive);
  const std::string asset = std::string(level::uploads_folder) + "/" + *name;
  if (!level::check_upload_name(*name)) {
    if (auto users = users_of(asset, api); !users.empty())
      return error_response(req, api, http::status::conflict, "conflict",
                            asset + " is in use by " + users + "; take it out of the level first",
                            keep_alive);
  }
  const level::upload_outcome out = level::delete_upload(api.levels_root, *name);
  if (out.result != level::upload_outcome::status::stored) return upload_error(req, api, out, keep_alive);
  if (api.state && api.state->asset_changed) api.state->asset_changed(api.levels_root / out.asset);
  return json_response(req, api, http::status::ok, json::object{{"deleted", out.asset}}, keep_alive);
}

// The answer to an upload, replace or delete that was not carried out.
http::message_generator upload_error(const request& req, const api_context& api,
                                     const level::upload_outcome& out, bool keep_alive) {
  using status = level::upload_outcome::status;
  switch (out.result) {
    case status::invalid_name:
      return error_response(req, api, http::status::bad_request, "invalid_argument", out.message, keep_alive);
    case status::invalid_file:
      return error_response(req, api, http::status::unprocessable_entity, "asset_error", out.message,
                            keep_alive);
    case status::exists:
      return error_response(req, api, http::status::conflict, "conflict", out.message, keep_alive);
    case status::not_found:
      return error_response(req, api, http::status::not_found, "not_found", out.message, keep_alive);
    case status::outside:
      return error_response(req, api, http::status::forbidden, "forbidden", out.message, keep_alive);
    case status::stored:
    case status::failed:
      break;
  }
  return error_response(req, api, http::status::internal_server_error, "internal", out.message, keep_alive);
}

// The PNG of a thumbnail, or the error that stands for it.
http::message_generator thumbnail_answer(const http_request_header& req, const api_context& api,
                                         bool keep_alive, const thumbnails::made& m) {
  if (!m.png)
    return error_response(req, api,
                          m.busy ? http::status::service_unavailable : http::status::unprocessable_entity,
                          m.busy ? "unavailable" : "asset_error", m.error, keep_alive);
  const bool unchanged = !m.etag.empty() && req[http::field::if_none_match] == m.etag;
  http::response<http::string_body> res{unchanged ? http::status::not_modified : http::status::ok,
                                        req.version()};
  res.set(http::field::server, "roomcast");
  add_security_headers(res, api.https, false);
  res.set(http::field::content_type, "image/png");
  // Behind a token: a browser may keep it, a shared cache may not; ask again to learn of a replace.
  res.set(http::field::cache_control, "private, no-cache");
  res.set(http::field::etag, m.etag);
  if (m.triangles) res.set("X-Triangles", std::to_string(*m.triangles));
  if (!m.timing.empty()) res.set("Server-Timing", m.timing);
  if (!unchanged && req.method() != http::verb::head) res.body().assign(m.png->begin(), m.png->end());
  res.content_length(unchanged ? 0 : m.png->size());
  res.keep_alive(keep_alive);
  return res;
}

// The file a thumbnail request names, or the answer that refuses it.
std::variant<std::filesystem::path, http::message_generator> thumbnail_file(const request& req,
                                                                            const api_context& api) {
  const bool keep_alive = req.keep_alive();
  const auto bad = [&](http::status status, std::string_view code, const std::string& message) {
    return error_response(req, api, status, code, message, keep_alive);
  };
  const auto path = query_param(req.target(), "path");
  if (!path)
    return bad(http::status::bad_request, "invalid_argument",
               "name the asset in the query: /api/assets/thumbnail?path=<path as GET /api/assets lists it>");
  const level::asset_kind kind = level::asset_kind_of(std::filesystem::path(*path).filename().string());
  if (kind != level::asset_kind::model && kind != level::asset_kind::texture)
    return bad(http::status::bad_request, "invalid_argument",
               "\"" + *path + "\" is not a model (.obj, .glb, .gltf) or an image (.png, .jpg, .jpeg)");
  for (const auto& part : std::filesystem::path(*path))
    if (part.string().starts_with("."))
      return bad(http::status::bad_request, "invalid_argument",
                 "\"" + *path + "\" names a hidden file or leaves the levels folder");
  auto file = level::resolve_under_root(api.levels_root, api.levels_root, *path);
  if (!file) return bad(http::status::bad_request, "invalid_argument", file.message());
  std::error_code ec;
  if (!std::filesystem::is_regular_file(*file, ec))
    return bad(http::status::not_found, "not_found", "no asset \"" + *path + "\"");
  return std::move(*file);
}

}  // namespace

bool is_thumbnail_request(const http_request_header& req) {
  return (req.method() == http::verb::get || req.method() == http::verb::head) &&
         target_path(req.target()) == "/api/assets/thumbnail";
}

void answer_thumbnail(http::request<http::string_body>&& req, const api_context& api,
                      std::function<void(http::message_generator)> send) {
  if (auto refused = check_participant(req, api)) return send(std::move(*refused));
  auto file = thumbnail_file(req, api);
  if (auto* refused = std::get_if<http::message_generator>(&file)) return send(std::move(*refused));
  if (!api.state || !api.state->thumbs)
    return send(error_response(req, api, http::status::service_unavailable, "unavailable",
                               "this server makes no thumbnails", req.keep_alive()));
  // The answer is made on the thumbnail thread: the request's header is all it needs.
  const bool keep_alive = req.keep_alive();
  auto header = std::make_shared<http_request_header>(std::move(req.base()));
  api.state->thumbs->get(std::get<std::filesystem::path>(file),
                         [header, api, keep_alive, send = std::move(send)](thumbnails::made m) {
                           send(thumbnail_answer(*header, api, keep_alive, m));
                         });
}

bool is_api_target(std::string_view target) {
  return target_path(target).starts_with("/api/");
}

bool waits_on_fleet(const http_request_header& req) {
  return target_path(req.target()) == "/api/sessions";
}

bool is_upload_request(const http_request_header& req) {
  return (req.method() == http::verb::post || req.method() == http::verb::put) &&
         target_path(req.target()) == "/api/assets";
}

std::uint64_t body_limit_for(const http_request_header& req, const api_context& api,
                             std::uint64_t default_limit) {
  return is_upload_request(req) ? api.max_upload_bytes : default_limit;
}

std::optional<http::message_generator> answer_before_body(const http_request_header& req,
                                                          const api_context& api, std::uint64_t small) {
  if (!is_upload_request(req)) return std::nullopt;
  const auto length = req[http::field::content_length];
  const bool chunked = !req[http::field::transfer_encoding].empty();  // length unknown
  std::uint64_t declared = 0;
  for (char c : length) {
    if (c < '0' || c > '9' || declared > api.max_upload_bytes) break;
    declared = declared * 10 + std::uint64_t(c - '0');
  }
  if (!chunked && declared <= small) return std::nullopt;
  if (auto refused = check_editor(req, api, false)) return refused;
  return check_size(req, api, declared, false);
}

http::message_generator api_error(const http_request_header& req, const api_context& api, http::status status,
                                  std::string_view code, std::string_view message) {
  return error_response(req, api, status, code, message, false);
}

http::message_generator handle_api_request(request&& req, const api_context& api) {
  const std::string_view path = target_path(req.target());
  const bool read = req.method() == http::verb::get || req.method() == http::verb::head;
  if (path == "/api/levels" && read) return levels_response(req, api);
  if (path == "/api/assets" && read) return assets_response(req, api);
  if (path == "/api/assets" && req.method() == http::verb::post) return upload_response(req, api);
  if (path == "/api/assets" && req.method() == http::verb::put) return upload_response(req, api);
  if (path == "/api/assets" && req.method() == http::verb::delete_) return delete_response(req, api);
  if (path == "/api/sessions" && read) return sessions_response(req, api);
  if (path == "/api/sessions" && req.method() == http::verb::post) return create_session_response(req, api);
  if (path == "/api/levels" || path == "/api/assets" || path == "/api/sessions") {
    http::response<http::string_body> res{http::status::method_not_allowed, req.version()};
    res.set(http::field::server, "roomcast");
    add_security_headers(res, api.https, false);
    res.set(http::field::allow, path == "/api/assets"   ? "GET, HEAD, POST, PUT, DELETE"
                                : path != "/api/levels" ? "GET, HEAD, POST"
                                                        : "GET, HEAD");
    res.set(http::field::content_type, "application/json");
    res.body() = R"({"error":{"code":"invalid_argument","message":"method not allowed"}})";
    res.keep_alive(req.keep_alive());
    res.prepare_payload();
    return res;
  }
  return error_response(req, api, http::status::not_found, "not_found", "no such API route",
                        req.keep_alive());
}

}  // namespace roomcast::server
