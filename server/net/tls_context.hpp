#pragma once

#include <filesystem>
#include <memory>
#include <mutex>

#include <boost/asio/ssl/context.hpp>

#include "common/result.hpp"

namespace roomcast::server {

// The server's TLS context from a PEM certificate (its chain after it, in the
// same file) and a PEM private key: TLS 1.2 and 1.3 only, forward-secret
// AEAD ciphers for 1.2 (1.3's own suites are all such). The files are checked
// first, each error naming the file and the option: missing or unreadable,
// no certificate or key in it, a key that is not the certificate's, a
// certificate expired or not yet valid.
result<std::shared_ptr<boost::asio::ssl::context>> make_tls_context(const std::filesystem::path& cert,
                                                                    const std::filesystem::path& key);

// The context new connections use, replaceable while the server runs (a
// renewed certificate on SIGHUP): a connection keeps the context it started
// with, so a reload drops nobody. Thread-safe.
class tls_files {
 public:
  // Loads the files once; the error says why they cannot serve.
  static result<std::shared_ptr<tls_files>> load(std::filesystem::path cert, std::filesystem::path key);

  std::shared_ptr<boost::asio::ssl::context> current() const;
  // Reads the files again; on an error the old context stays in use.
  result<bool> reload();

  tls_files(std::filesystem::path cert, std::filesystem::path key,
            std::shared_ptr<boost::asio::ssl::context> context);

 private:
  const std::filesystem::path cert_, key_;
  mutable std::mutex mutex_;
  std::shared_ptr<boost::asio::ssl::context> context_;
};

}  // namespace roomcast::server
