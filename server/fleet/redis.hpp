#pragma once

#include <chrono>
#include <cstdint>
#include <memory>
#include <string>
#include <string_view>
#include <vector>

#include "common/result.hpp"

struct redisContext;

namespace roomcast::fleet {

// Where Redis listens: "redis://HOST:PORT" (the port defaults to 6379).
struct redis_address {
  std::string host;
  std::uint16_t port = 6379;
  std::string url() const { return "redis://" + host + ":" + std::to_string(port); }
};
result<redis_address> parse_redis_url(std::string_view url);

// One reply, copied out of hiredis: a value, or an error Redis answered with
// (a refused script is one: its text starts with the script's code word).
struct redis_reply {
  enum class kind { nil, integer, string, status, error, array };
  kind type = kind::nil;
  std::int64_t integer = 0;
  std::string text;  // string, status and error
  std::vector<redis_reply> items;

  bool is_error() const { return type == kind::error; }
  bool is_nil() const { return type == kind::nil; }
  // The text of an error reply starts with `code` ("FENCED", "GAP", ...).
  bool error_is(std::string_view code) const;
};

// One connection to Redis, on hiredis's blocking API with a timeout on
// connecting and on each reply, so a Redis that is down or stalled costs a
// caller at most that long. A connection that failed is made again on the
// next command. Not thread-safe: each thread that talks to Redis has its own.
class redis_connection {
 public:
  redis_connection(redis_address where, std::chrono::milliseconds timeout);
  ~redis_connection();
  redis_connection(const redis_connection&) = delete;
  redis_connection& operator=(const redis_connection&) = delete;

  // Sends one command (binary-safe arguments) and waits for its reply. An
  // error is a connection that failed or timed out: then whether the command
  // took effect is not known. A reply Redis refused with is a redis_reply.
  result<redis_reply> command(const std::vector<std::string>& args);
  // The same, waiting up to `timeout` for the reply (for XREAD BLOCK).
  result<redis_reply> command(const std::vector<std::string>& args, std::chrono::milliseconds timeout);

  const redis_address& address() const { return where_; }

 private:
  result<bool> connect();
  void drop();

  redis_address where_;
  std::chrono::milliseconds timeout_;
  redisContext* context_ = nullptr;
};

}  // namespace roomcast::fleet
