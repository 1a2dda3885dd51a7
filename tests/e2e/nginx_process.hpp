#pragma once

#include <sys/types.h>

#include <cstdint>
#include <filesystem>
#include <string>

namespace roomcast::test {

// A port nobody listens on now (the kernel's choice for port 0), for a
// program that cannot be told to listen on port 0, as nginx.
std::uint16_t free_port();

// Whether nginx is on the PATH (the tests that need it skip otherwise).
bool have_nginx();

// nginx in the foreground with the configuration `conf`, written to
// `dir`/nginx.conf (`dir` is its prefix); stopped (SIGTERM, then waited for)
// when the object goes.
class nginx_process {
 public:
  nginx_process(const std::filesystem::path& dir, const std::string& conf);
  ~nginx_process();
  nginx_process(const nginx_process&) = delete;
  nginx_process& operator=(const nginx_process&) = delete;

  // Waits (up to long_wait) until 127.0.0.1:port takes a connection; false
  // when it did not (nginx.conf refused: see error.log in `dir`).
  bool wait_listening(std::uint16_t port);

 private:
  pid_t pid_ = -1;
};

}  // namespace roomcast::test
