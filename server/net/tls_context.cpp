#include "server/net/tls_context.hpp"

#include <openssl/asn1.h>
#include <openssl/bio.h>
#include <openssl/err.h>
#include <openssl/pem.h>
#include <openssl/ssl.h>
#include <openssl/x509.h>

#include <string>
#include <string_view>

#include "common/files.hpp"

namespace roomcast::server {
namespace {

namespace ssl = boost::asio::ssl;
namespace fs = std::filesystem;

// A PEM file of a few certificates is a few kilobytes; a megabyte is plenty.
constexpr std::uint64_t max_pem_bytes = 1 << 20;

// Mozilla's "intermediate" list for TLS 1.2: ECDHE only (no finite-field
// DHE, which would need parameters of our own), AEAD only.
constexpr const char* tls12_ciphers =
    "ECDHE-ECDSA-AES128-GCM-SHA256:ECDHE-RSA-AES128-GCM-SHA256:"
    "ECDHE-ECDSA-AES256-GCM-SHA384:ECDHE-RSA-AES256-GCM-SHA384:"
    "ECDHE-ECDSA-CHACHA20-POLY1305:ECDHE-RSA-CHACHA20-POLY1305";

struct bio_deleter {
  void operator()(BIO* b) const { BIO_free(b); }
};
struct x509_deleter {
  void operator()(X509* x) const { X509_free(x); }
};
struct key_deleter {
  void operator()(EVP_PKEY* k) const { EVP_PKEY_free(k); }
};
using bio_ptr = std::unique_ptr<BIO, bio_deleter>;

bio_ptr memory_bio(const std::string& pem) {
  return bio_ptr(BIO_new_mem_buf(pem.data(), int(pem.size())));
}

std::string asn1_time_text(const ASN1_TIME* t) {
  bio_ptr out(BIO_new(BIO_s_mem()));
  if (!out || ASN1_TIME_print(out.get(), t) != 1) return "?";
  char* data = nullptr;
  const long n = BIO_get_mem_data(out.get(), &data);
  return std::string(data, std::size_t(n));
}

result<std::string> read_pem(std::string_view option, const fs::path& file) {
  auto text = common::read_bounded(file, max_pem_bytes);
  if (!text) return error{std::string(option) + " " + file.string() + ": " + text.message()};
  return text;
}

// The first certificate of the file (the server's own), checked for its dates.
result<std::unique_ptr<X509, x509_deleter>> leaf_certificate(const fs::path& file, const std::string& pem) {
  const std::string where = "--tls-cert " + file.string();
  auto bio = memory_bio(pem);
  std::unique_ptr<X509, x509_deleter> cert(PEM_read_bio_X509(bio.get(), nullptr, nullptr, nullptr));
  ERR_clear_error();
  if (!cert) return error{where + ": holds no PEM certificate (-----BEGIN CERTIFICATE-----)"};
  if (X509_cmp_current_time(X509_get0_notAfter(cert.get())) < 0)
    return error{where + ": the certificate expired on " + asn1_time_text(X509_get0_notAfter(cert.get()))};
  if (X509_cmp_current_time(X509_get0_notBefore(cert.get())) > 0)
    return error{where + ": the certificate is not valid before " +
                 asn1_time_text(X509_get0_notBefore(cert.get()))};
  return cert;
}

result<std::unique_ptr<EVP_PKEY, key_deleter>> private_key(const fs::path& file, const std::string& pem) {
  auto bio = memory_bio(pem);
  // No passphrase callback: an encrypted key cannot be read unattended.
  std::unique_ptr<EVP_PKEY, key_deleter> key(PEM_read_bio_PrivateKey(
      bio.get(), nullptr, [](char*, int, int, void*) { return 0; }, nullptr));
  ERR_clear_error();
  if (!key)
    return error{"--tls-key " + file.string() +
                 ": holds no PEM private key (or it is encrypted: the server cannot ask for a passphrase)"};
  return key;
}

std::string openssl_error() {
  const unsigned long e = ERR_get_error();
  ERR_clear_error();
  char text[256];
  ERR_error_string_n(e, text, sizeof text);
  return text;
}

}  // namespace

result<std::shared_ptr<ssl::context>> make_tls_context(const fs::path& cert_file, const fs::path& key_file) {
  auto cert_pem = read_pem("--tls-cert", cert_file);
  if (!cert_pem) return cert_pem.err();
  auto key_pem = read_pem("--tls-key", key_file);
  if (!key_pem) return key_pem.err();
  auto cert = leaf_certificate(cert_file, *cert_pem);
  if (!cert) return cert.err();
  auto key = private_key(key_file, *key_pem);
  if (!key) return key.err();
  if (X509_check_private_key(cert->get(), key->get()) != 1) {
    ERR_clear_error();
    return error{"--tls-key " + key_file.string() + ": is not the key of the certificate in --tls-cert " +
                 cert_file.string()};
  }

  auto ctx = std::make_shared<ssl::context>(ssl::context::tls_server);
  SSL_CTX* native = ctx->native_handle();
  SSL_CTX_set_min_proto_version(native, TLS1_2_VERSION);
  SSL_CTX_set_options(native, SSL_OP_NO_COMPRESSION | SSL_OP_NO_RENEGOTIATION);
  if (SSL_CTX_set_cipher_list(native, tls12_ciphers) != 1)
    return error{"TLS: the cipher list is refused: " + openssl_error()};
  boost::system::error_code ec;
  ctx->use_certificate_chain(boost::asio::buffer(*cert_pem), ec);
  if (ec) return error{"--tls-cert " + cert_file.string() + ": " + ec.message()};
  ctx->use_private_key(boost::asio::buffer(*key_pem), ssl::context::pem, ec);
  if (ec) return error{"--tls-key " + key_file.string() + ": " + ec.message()};
  return ctx;
}

tls_files::tls_files(fs::path cert, fs::path key, std::shared_ptr<ssl::context> context)
    : cert_(std::move(cert)), key_(std::move(key)), context_(std::move(context)) {}

result<std::shared_ptr<tls_files>> tls_files::load(fs::path cert, fs::path key) {
  auto ctx = make_tls_context(cert, key);
  if (!ctx) return ctx.err();
  return std::make_shared<tls_files>(std::move(cert), std::move(key), std::move(*ctx));
}

std::shared_ptr<ssl::context> tls_files::current() const {
  std::lock_guard lock(mutex_);
  return context_;
}

result<bool> tls_files::reload() {
  auto ctx = make_tls_context(cert_, key_);
  if (!ctx) return ctx.err();
  std::lock_guard lock(mutex_);
  context_ = std::move(*ctx);
  return true;
}

}  // namespace roomcast::server
