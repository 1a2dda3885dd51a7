#pragma once

#include <string>
#include <string_view>

#include <boost/beast/http/message.hpp>

#include "common/result.hpp"

namespace roomcast::server {

// Where a request was sent as its client sees it: the scheme ("http" or
// "https") and the host with its port ("levels.example.org:8443"); host is
// empty when the request named none (HTTP/1.0) or an invalid one. From a
// trusted reverse proxy, its X-Forwarded-Proto and X-Forwarded-Host win over
// the connection's own (TLS or not) and the Host header; from anyone else
// they are ignored, since a client could claim any address with them.
struct request_origin {
  std::string scheme;
  std::string host;
};
request_origin origin_of(const boost::beast::http::request_header<>& req, bool encrypted,
                         bool from_trusted_proxy);

// What links in an answer start with: the public URL when the server has
// one, else the request's own "scheme://host", else "" (links stay relative).
std::string link_base(const request_origin& origin, const std::string& public_url);

// Whether a Host value may be written into a link: a name or address and an
// optional port, nothing that could end the authority.
bool is_valid_host(std::string_view host);

// --public-url in the form links use: "scheme://host[:port]" with scheme
// http or https, lower case, no default port, no path ("/" is dropped).
// The error says what is wrong with it.
result<std::string> normalize_public_url(std::string_view url);

}  // namespace roomcast::server
