#include "server/fleet/redis.hpp"

#include <charconv>

#include <hiredis/hiredis.h>

namespace roomcast::fleet {
namespace {

timeval to_timeval(std::chrono::milliseconds ms) {
  timeval tv{};
  tv.tv_sec = ms.count() / 1000;
  tv.tv_usec = (ms.count() % 1000) * 1000;
  return tv;
}

redis_reply copy_reply(const redisReply& r) {
  redis_reply out;
  switch (r.type) {
    case REDIS_REPLY_INTEGER:
      out.type = redis_reply::kind::integer;
      out.integer = r.integer;
      break;
    case REDIS_REPLY_STRING:
    case REDIS_REPLY_STATUS:
    case REDIS_REPLY_ERROR:
      out.type = r.type == REDIS_REPLY_STRING   ? redis_reply::kind::string
                 : r.type == REDIS_REPLY_STATUS ? redis_reply::kind::status
                                                : redis_reply::kind::error;
      out.text.assign(r.str, r.len);
      break;
    case REDIS_REPLY_ARRAY:
      out.type = redis_reply::kind::array;
      out.items.reserve(r.elements);
      for (std::size_t i = 0; i < r.elements; ++i) out.items.push_back(copy_reply(*r.element[i]));
      break;
    default:
      break;
  }
  return out;
}

}  // namespace

result<redis_address> parse_redis_url(std::string_view url) {
  constexpr std::string_view scheme = "redis://";
  if (!url.starts_with(scheme))
    return error{"--redis " + std::string(url) + ": expected redis://HOST[:PORT]"};
  std::string_view rest = url.substr(scheme.size());
  if (!rest.empty() && rest.back() == '/') rest.remove_suffix(1);
  redis_address out;
  const auto colon = rest.rfind(':');
  if (colon != std::string_view::npos) {
    const std::string_view port = rest.substr(colon + 1);
    unsigned value = 0;
    const auto [end, ec] = std::from_chars(port.data(), port.data() + port.size(), value);
    if (ec != std::errc{} || end != port.data() + port.size() || value == 0 || value > 65535)
      return error{"--redis " + std::string(url) + ": the port must be a number in 1..65535"};
    out.port = std::uint16_t(value);
    rest = rest.substr(0, colon);
  }
  if (rest.empty() || rest.find_first_of("/@?# ") != std::string_view::npos)
    return error{"--redis " + std::string(url) + ": expected redis://HOST[:PORT]"};
  out.host = std::string(rest);
  return out;
}

bool redis_reply::error_is(std::string_view code) const {
  return type == kind::error && text.starts_with(code) &&
         (text.size() == code.size() || text[code.size()] == ' ');
}

redis_connection::redis_connection(redis_address where, std::chrono::milliseconds timeout)
    : where_(std::move(where)), timeout_(timeout) {}

redis_connection::~redis_connection() {
  drop();
}

void redis_connection::drop() {
  if (context_) redisFree(context_);
  context_ = nullptr;
}

result<bool> redis_connection::connect() {
  if (context_) return true;
  context_ = redisConnectWithTimeout(where_.host.c_str(), where_.port, to_timeval(timeout_));
  if (!context_) return error{"redis " + where_.url() + ": cannot allocate a connection"};
  if (context_->err) {
    std::string why = context_->errstr;
    drop();
    return error{"redis " + where_.url() + ": " + why};
  }
  redisSetTimeout(context_, to_timeval(timeout_));
  return true;
}

result<redis_reply> redis_connection::command(const std::vector<std::string>& args) {
  return command(args, timeout_);
}

result<redis_reply> redis_connection::command(const std::vector<std::string>& args,
                                              std::chrono::milliseconds timeout) {
  if (auto up = connect(); !up) return up.err();
  std::vector<const char*> argv;
  std::vector<std::size_t> lengths;
  argv.reserve(args.size());
  lengths.reserve(args.size());
  for (const std::string& a : args) {
    argv.push_back(a.data());
    lengths.push_back(a.size());
  }
  if (timeout != timeout_) redisSetTimeout(context_, to_timeval(timeout));
  auto* reply =
      static_cast<redisReply*>(redisCommandArgv(context_, int(argv.size()), argv.data(), lengths.data()));
  if (!reply) {
    std::string why = context_->errstr;
    drop();  // a reply half read leaves the connection unusable
    return error{"redis " + where_.url() + ": " + why};
  }
  if (timeout != timeout_) redisSetTimeout(context_, to_timeval(timeout_));
  redis_reply out = copy_reply(*reply);
  freeReplyObject(reply);
  return out;
}

}  // namespace roomcast::fleet
