#pragma once

#include <filesystem>
#include <string>

#include "tests/test_support.hpp"

namespace roomcast::test {

// A certificate authority made for one test with the openssl command line,
// in a folder of its own: its certificate (ca.pem) for clients to trust,
// and server certificates it signs on demand. Throws when openssl fails.
class test_ca {
 public:
  test_ca();

  struct issued {
    std::filesystem::path cert, key;  // PEM; cert holds the chain (the leaf, then the CA)
  };
  // A certificate for localhost, roomcast.test and 127.0.0.1, valid for
  // `days` from now; days < 0 makes one that has expired already.
  issued issue(const std::string& name, int days = 2) const;
  const std::filesystem::path& ca_file() const { return ca_; }
  const std::filesystem::path& dir() const { return dir_.path(); }

 private:
  temp_dir dir_;
  std::filesystem::path ca_, ca_key_;
};

// Runs a shell command, its output to `log`; throws with the log when it fails.
void run_checked(const std::string& command, const std::filesystem::path& log);

}  // namespace roomcast::test
