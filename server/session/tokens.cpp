#include "server/session/tokens.hpp"

#include <sys/random.h>

#include <array>
#include <cctype>
#include <cstdint>
#include <random>

namespace roomcast::server {

std::string_view to_string(participant_role role) {
  return role == participant_role::editor ? "editor" : "viewer";
}

std::string random_token() {
  std::array<std::uint8_t, 16> bytes{};
  std::size_t got = 0;
  while (got < bytes.size()) {
    const ssize_t n = getrandom(bytes.data() + got, bytes.size() - got, 0);
    if (n <= 0) break;
    got += std::size_t(n);
  }
  if (got < bytes.size()) {
    // getrandom cannot fail on Linux >= 3.17 for 16 bytes; kept for other kernels.
    std::random_device rd;
    for (auto& b : bytes) b = std::uint8_t(rd());
  }
  static constexpr char hex[] = "0123456789abcdef";
  std::string out;
  for (std::uint8_t b : bytes) {
    out.push_back(hex[b >> 4]);
    out.push_back(hex[b & 15]);
  }
  return out;
}

namespace {
std::string url_encode(std::string_view s) {
  static constexpr char hex[] = "0123456789ABCDEF";
  std::string out;
  for (unsigned char c : s) {
    if (std::isalnum(c) || c == '-' || c == '_' || c == '.' || c == '~') {
      out.push_back(char(c));
    } else {
      out.push_back('%');
      out.push_back(hex[c >> 4]);
      out.push_back(hex[c & 15]);
    }
  }
  return out;
}
}  // namespace

std::string session_link(std::string_view session, std::string_view token) {
  // The token goes in the fragment, which a browser never sends: no access
  // log, proxy or Referer sees it.
  return "/?session=" + url_encode(session) + "#token=" + url_encode(token);
}

bool tokens_equal(std::string_view a, std::string_view b) {
  if (a.size() != b.size()) return false;
  volatile unsigned char diff = 0;
  for (std::size_t i = 0; i < a.size(); ++i)
    diff = diff | (static_cast<unsigned char>(a[i]) ^ static_cast<unsigned char>(b[i]));
  return diff == 0;
}

token_pair::token_pair(std::string editor) : editor_(std::move(editor)) {
  if (editor_.empty()) editor_ = random_token();
  do viewer_ = random_token();
  while (viewer_ == editor_);
}

token_pair::token_pair(std::string editor, std::string viewer)
    : editor_(std::move(editor)), viewer_(std::move(viewer)) {
  if (editor_.empty()) editor_ = random_token();
  while (viewer_.empty() || viewer_ == editor_) viewer_ = random_token();
}

void token_pair::regenerate(participant_role role) {
  std::string& t = role == participant_role::editor ? editor_ : viewer_;
  const std::string old = t;
  do t = random_token();
  while (t == old || editor_ == viewer_);
}

void token_pair::set(std::string editor, std::string viewer) {
  editor_ = std::move(editor);
  viewer_ = std::move(viewer);
}

std::optional<participant_role> token_pair::role_for(std::string_view token) const {
  // Both comparisons always run, so the time does not tell which role matched.
  const bool editor = tokens_equal(token, editor_);
  const bool viewer = tokens_equal(token, viewer_);
  if (editor) return participant_role::editor;
  if (viewer) return participant_role::viewer;
  return std::nullopt;
}

std::optional<participant_role> session_tokens::role_for(std::string_view token) const {
  std::lock_guard lock(mutex_);
  return pair_.role_for(token);
}

std::string session_tokens::editor() const {
  std::lock_guard lock(mutex_);
  return pair_.editor();
}

std::string session_tokens::viewer() const {
  std::lock_guard lock(mutex_);
  return pair_.viewer();
}

void session_tokens::regenerate(participant_role role) {
  std::lock_guard lock(mutex_);
  pair_.regenerate(role);
}

void session_tokens::set(std::string editor, std::string viewer) {
  std::lock_guard lock(mutex_);
  pair_.set(std::move(editor), std::move(viewer));
}

}  // namespace roomcast::server
