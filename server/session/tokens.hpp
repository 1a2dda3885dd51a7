#pragma once

#include <mutex>
#include <optional>
#include <string>
#include <string_view>

namespace roomcast::server {

enum class participant_role { editor, viewer };
std::string_view to_string(participant_role role);

// 128 random bits from the kernel (getrandom), as 32 lowercase hex digits.
std::string random_token();

// The link a user shares, relative to the server: "/?session=<s>#token=<t>",
// both percent-encoded.
std::string session_link(std::string_view session, std::string_view token);

// Compares in time that depends only on the length, never on where they differ.
bool tokens_equal(std::string_view a, std::string_view b);

// The tokens of the two roles; which one a client shows decides its role.
// Fixed at start; safe to read from any thread.
class token_pair {
 public:
  // An empty editor token is replaced with a random one; the viewer's is always random.
  explicit token_pair(std::string editor = {});
  // Both given (a session recovered from disk); an empty one is made random.
  token_pair(std::string editor, std::string viewer);

  const std::string& editor() const { return editor_; }
  const std::string& viewer() const { return viewer_; }
  std::optional<participant_role> role_for(std::string_view token) const;
  void regenerate(participant_role role);
  // Both replaced (fleet mode: another node made a new link).
  void set(std::string editor, std::string viewer);

 private:
  std::string editor_;
  std::string viewer_;
};

// A session's two tokens, which an editor may regenerate while clients read
// them: safe to use from any thread. Lives as long as its session.
class session_tokens {
 public:
  explicit session_tokens(std::string editor = {}) : pair_(std::move(editor)) {}
  explicit session_tokens(token_pair pair) : pair_(std::move(pair)) {}

  std::optional<participant_role> role_for(std::string_view token) const;
  std::string editor() const;
  std::string viewer() const;
  // Replaces the token of `role` with a fresh random one.
  void regenerate(participant_role role);
  void set(std::string editor, std::string viewer);

 private:
  mutable std::mutex mutex_;
  token_pair pair_;
};

}  // namespace roomcast::server
