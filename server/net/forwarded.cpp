#include "server/net/forwarded.hpp"

#include <cctype>

#include "server/net/boost_names.hpp"

namespace roomcast::server {
namespace {

// The first of a comma-separated header's values, without spaces: a chain
// of proxies appends its own, and the first is the one the client used.
std::string_view first_value(std::string_view v) {
  v = v.substr(0, v.find(','));
  while (!v.empty() && v.front() == ' ') v.remove_prefix(1);
  while (!v.empty() && v.back() == ' ') v.remove_suffix(1);
  return v;
}

std::string lower(std::string_view s) {
  std::string out(s);
  for (char& c : out) c = char(std::tolower(static_cast<unsigned char>(c)));
  return out;
}

}  // namespace

bool is_valid_host(std::string_view host) {
  if (host.empty() || host.size() > 255) return false;
  for (char c : host)
    if (!std::isalnum(static_cast<unsigned char>(c)) && c != '.' && c != '-' && c != ':' && c != '[' &&
        c != ']' && c != '_')
      return false;
  return true;
}

request_origin origin_of(const http::request_header<>& req, bool encrypted, bool from_trusted_proxy) {
  request_origin o{encrypted ? "https" : "http", std::string(req[http::field::host])};
  if (from_trusted_proxy) {
    const std::string proto = lower(first_value(req["X-Forwarded-Proto"]));
    if (proto == "http" || proto == "https") o.scheme = proto;
    if (const std::string_view host = first_value(req["X-Forwarded-Host"]); !host.empty()) o.host = host;
  }
  if (!is_valid_host(o.host)) o.host.clear();
  return o;
}

result<std::string> normalize_public_url(std::string_view url) {
  const auto bad = [&](const std::string& why) {
    return error{"--public-url " + std::string(url) + ": " + why +
                 " (e.g. https://levels.example.org or https://192.168.1.20:8443)"};
  };
  const std::size_t sep = url.find("://");
  if (sep == std::string_view::npos) return bad("must start with https:// or http://");
  const std::string scheme = lower(url.substr(0, sep));
  if (scheme != "http" && scheme != "https") return bad("must start with https:// or http://");
  std::string_view rest = url.substr(sep + 3);
  if (rest.ends_with('/')) rest.remove_suffix(1);
  if (rest.find_first_of("/?#") != std::string_view::npos)
    return bad("must name no path: the server is reached at the root of its address");
  if (rest.find('@') != std::string_view::npos) return bad("must hold no user name");
  if (!is_valid_host(rest)) return bad("must name a host");
  std::string host = lower(rest);
  const std::string default_port = scheme == "https" ? ":443" : ":80";
  if (host.ends_with(default_port)) host.resize(host.size() - default_port.size());
  return scheme + "://" + host;
}

std::string link_base(const request_origin& origin, const std::string& public_url) {
  if (!public_url.empty()) return public_url;
  if (origin.host.empty()) return {};
  return origin.scheme + "://" + origin.host;
}

}  // namespace roomcast::server
