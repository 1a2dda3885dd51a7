#pragma once

#include <optional>
#include <string>
#include <string_view>

namespace roomcast::server {

enum class participant_role { editor, viewer };
std::string_view to_string(participant_role role);

// 128 random bits from the kernel (getrandom), as 32 lowercase hex digits.
std::string random_token();

// Compares in time that depends only on the length, never on where they differ.
bool tokens_equal(std::string_view a, std::string_view b);

// The tokens of the two roles; which one a client shows decides its role.
// Fixed at start; safe to read from any thread.
class token_pair {
 public:
  // An empty editor token is replaced with a random one; the viewer's is always random.
  explicit token_pair(std::string editor = {});

  const std::string& editor() const { return editor_; }
  const std::string& viewer() const { return viewer_; }
  std::optional<participant_role> role_for(std::string_view token) const;

 private:
  std::string editor_;
  std::string viewer_;
};

}  // namespace roomcast::server
