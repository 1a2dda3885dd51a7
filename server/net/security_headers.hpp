#pragma once

#include <boost/beast/http/field.hpp>

namespace roomcast::server {

// What the page is allowed to load (docs/http-api.md "Headers"): its own
// scripts, styles and images, frames decoded from blobs, and fetch and
// WebSocket to its own origin ('self' covers ws: and wss: of the same host).
// Nothing inline, and no page may frame it.
inline constexpr const char* page_content_security_policy =
    "default-src 'none'; script-src 'self'; style-src 'self'; img-src 'self' blob:; connect-src 'self'; "
    "base-uri 'none'; form-action 'none'; frame-ancestors 'none'";

// The headers every response carries, whatever produced it: no MIME sniffing,
// no Referer (a link's address must not travel to another site), and over
// HTTPS a year of HSTS. `page`: the response is an HTML page, which also gets
// the Content-Security-Policy and is never cached (its address held a token).
template <class Fields>
void add_security_headers(Fields& fields, bool https, bool page) {
  namespace http = boost::beast::http;
  fields.set("X-Content-Type-Options", "nosniff");
  fields.set("Referrer-Policy", "no-referrer");
  if (https) fields.set(http::field::strict_transport_security, "max-age=31536000");
  if (!page) return;
  fields.set("Content-Security-Policy", page_content_security_policy);
  fields.set(http::field::cache_control, "no-store");
}

}  // namespace roomcast::server
