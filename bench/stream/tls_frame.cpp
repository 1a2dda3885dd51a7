// What TLS costs the server per frame: encrypting one frame's bytes into TLS
// records (OpenSSL, the server's own context from make_tls_context), against
// copying the same bytes, which a plain socket write costs anyway. The frame
// is random bytes of a 720p JPEG's size: TLS never compresses, so only the
// length matters. See docs/performance.md "TLS".
#include <openssl/bio.h>
#include <openssl/ssl.h>

#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <random>
#include <stdexcept>
#include <string>
#include <vector>

#include <benchmark/benchmark.h>

#include "server/net/tls_context.hpp"

namespace {

namespace fs = std::filesystem;

// An H.264 frame of the walk at 4 Mbit/s and 60 fps (the video stream's
// average, docs/performance.md), the JPEG q75 of the default level's
// 1280x720 frame, and a busier 720p frame at a higher quality.
constexpr std::int64_t walk_720p_h264 = 8300;
constexpr std::int64_t default_720p_jpeg = 60741;
constexpr std::int64_t busy_720p_jpeg = 256 * 1024;

std::vector<unsigned char> frame_bytes(std::size_t n) {
  std::vector<unsigned char> v(n);
  std::mt19937 rng(7);
  for (auto& b : v) b = static_cast<unsigned char>(rng());
  return v;
}

// The server's context on a throwaway self-signed certificate.
std::shared_ptr<boost::asio::ssl::context> server_context() {
  const fs::path dir = fs::temp_directory_path() / "roomcast-bench-tls";
  fs::create_directories(dir);
  const std::string cmd =
      "openssl req -x509 -newkey ec -pkeyopt ec_paramgen_curve:prime256v1 -nodes -days 1 "
      "-subj /CN=localhost -keyout '" +
      (dir / "key.pem").string() + "' -out '" + (dir / "cert.pem").string() + "' >/dev/null 2>&1";
  if (std::system(cmd.c_str()) != 0) throw std::runtime_error("openssl could not make a certificate");
  auto ctx = roomcast::server::make_tls_context(dir / "cert.pem", dir / "key.pem");
  fs::remove_all(dir);
  if (!ctx) throw std::runtime_error(ctx.message());
  return *ctx;
}

// A server and a client SSL joined by memory BIOs, handshake done.
struct tls_pair {
  SSL* server = nullptr;
  SSL* client = nullptr;
  BIO* to_client = nullptr;  // what the server writes
  BIO* to_server = nullptr;

  tls_pair(SSL_CTX* server_ctx, int version, const char* suite) {
    SSL_CTX* cctx = SSL_CTX_new(TLS_client_method());
    SSL_CTX_set_min_proto_version(cctx, version);
    SSL_CTX_set_max_proto_version(cctx, version);
    if (version == TLS1_3_VERSION)
      SSL_CTX_set_ciphersuites(cctx, suite);
    else
      SSL_CTX_set_cipher_list(cctx, suite);
    server = SSL_new(server_ctx);
    client = SSL_new(cctx);
    SSL_CTX_free(cctx);
    to_client = BIO_new(BIO_s_mem());
    to_server = BIO_new(BIO_s_mem());
    // Each SSL holds both BIOs (one to read, one to write): one more reference each.
    BIO_up_ref(to_client);
    BIO_up_ref(to_server);
    SSL_set_bio(server, to_server, to_client);
    SSL_set_bio(client, to_client, to_server);
    SSL_set_accept_state(server);
    SSL_set_connect_state(client);
    for (int i = 0; i < 20 && !(SSL_is_init_finished(server) && SSL_is_init_finished(client)); ++i) {
      SSL_do_handshake(client);
      SSL_do_handshake(server);
    }
    if (!SSL_is_init_finished(server))
      throw std::runtime_error("no TLS handshake with " + std::string(suite));
    // TLS 1.3 session tickets are waiting for the client: read them away.
    char sink[256];
    SSL_read(client, sink, sizeof sink);
  }
  ~tls_pair() {
    SSL_free(server);
    SSL_free(client);  // the BIOs go with their last SSL
  }
};

void encrypt_frame(benchmark::State& state, int version, const char* suite) {
  static const auto ctx = server_context();
  tls_pair pair(ctx->native_handle(), version, suite);
  const auto frame = frame_bytes(std::size_t(state.range(0)));
  std::vector<unsigned char> wire(frame.size() + 64 * 1024);
  std::size_t sent = 0;
  for (auto _ : state) {
    if (SSL_write(pair.server, frame.data(), int(frame.size())) != int(frame.size()))
      throw std::runtime_error("SSL_write failed");
    // What the socket write would take: the records, out of OpenSSL's buffer.
    sent = std::size_t(BIO_read(pair.to_client, wire.data(), int(wire.size())));
    benchmark::DoNotOptimize(wire.data());
  }
  state.SetBytesProcessed(state.iterations() * state.range(0));
  state.counters["wire_bytes"] = double(sent);
}

void BM_TlsEncryptFrame_13_AES128GCM(benchmark::State& s) {
  encrypt_frame(s, TLS1_3_VERSION, "TLS_AES_128_GCM_SHA256");
}
void BM_TlsEncryptFrame_13_AES256GCM(benchmark::State& s) {
  encrypt_frame(s, TLS1_3_VERSION, "TLS_AES_256_GCM_SHA384");
}
void BM_TlsEncryptFrame_13_CHACHA20(benchmark::State& s) {
  encrypt_frame(s, TLS1_3_VERSION, "TLS_CHACHA20_POLY1305_SHA256");
}
void BM_TlsEncryptFrame_12_AES128GCM(benchmark::State& s) {
  encrypt_frame(s, TLS1_2_VERSION, "ECDHE-ECDSA-AES128-GCM-SHA256");
}

// The baseline: the bytes copied once, as into a plain socket's buffer.
void BM_PlainCopyFrame(benchmark::State& state) {
  const auto frame = frame_bytes(std::size_t(state.range(0)));
  std::vector<unsigned char> wire(frame.size());
  for (auto _ : state) {
    std::memcpy(wire.data(), frame.data(), frame.size());
    benchmark::DoNotOptimize(wire.data());
  }
  state.SetBytesProcessed(state.iterations() * state.range(0));
}

#define FRAME_SIZES \
  Arg(walk_720p_h264)->Arg(default_720p_jpeg)->Arg(busy_720p_jpeg)->Unit(benchmark::kMicrosecond)
BENCHMARK(BM_PlainCopyFrame)->FRAME_SIZES;
BENCHMARK(BM_TlsEncryptFrame_13_AES128GCM)->FRAME_SIZES;
BENCHMARK(BM_TlsEncryptFrame_13_AES256GCM)->FRAME_SIZES;
BENCHMARK(BM_TlsEncryptFrame_13_CHACHA20)->FRAME_SIZES;
BENCHMARK(BM_TlsEncryptFrame_12_AES128GCM)->FRAME_SIZES;

}  // namespace

BENCHMARK_MAIN();
