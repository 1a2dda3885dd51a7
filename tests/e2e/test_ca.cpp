#include "tests/e2e/test_ca.hpp"

#include <cstdlib>
#include <fstream>
#include <sstream>
#include <stdexcept>

namespace roomcast::test {

namespace fs = std::filesystem;

void run_checked(const std::string& command, const fs::path& log) {
  const std::string line = command + " >>'" + log.string() + "' 2>&1";
  if (std::system(line.c_str()) == 0) return;
  std::ifstream in(log);
  std::stringstream s;
  s << in.rdbuf();
  throw std::runtime_error("failed: " + command + "\n" + s.str());
}

test_ca::test_ca() : ca_(dir_.path() / "ca.pem"), ca_key_(dir_.path() / "ca.key") {
  run_checked("cd '" + dir_.path().string() +
                  "' && openssl req -x509 -newkey ec -pkeyopt ec_paramgen_curve:prime256v1 -nodes "
                  "-keyout ca.key -out ca.pem -days 3 -subj '/CN=roomcast test CA'",
              dir_.path() / "openssl.log");
}

test_ca::issued test_ca::issue(const std::string& name, int days) const {
  const fs::path& d = dir_.path();
  dir_.write(name + ".ext", "subjectAltName=DNS:localhost,DNS:roomcast.test,IP:127.0.0.1\n");
  const std::string cd = "cd '" + d.string() + "' && ";
  const fs::path log = d / "openssl.log";
  run_checked(cd + "openssl req -newkey ec -pkeyopt ec_paramgen_curve:prime256v1 -nodes -keyout " + name +
                  ".key -out " + name + ".csr -subj '/CN=localhost'",
              log);
  run_checked(cd + "openssl x509 -req -in " + name + ".csr -CA ca.pem -CAkey ca.key -set_serial " +
                  std::to_string(std::hash<std::string>{}(name) % 1000000 + 2) + " -days " +
                  std::to_string(days) + " -extfile " + name + ".ext -out " + name + ".leaf.pem",
              log);
  run_checked(cd + "(cat " + name + ".leaf.pem ca.pem > " + name + ".pem)", log);
  return {d / (name + ".pem"), d / (name + ".key")};
}

}  // namespace roomcast::test
