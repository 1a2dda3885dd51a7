#pragma once

#include "server/session/op_log.hpp"
#include "server/session/session_persistence.hpp"

namespace roomcast::server {

// The op log of a session that runs alone: its journal on disk
// (session_persistence), or memory only when it has no store. This node
// decides every op. Lives as long as its session; strand only.
class journal_op_log final : public op_log {
 public:
  explicit journal_op_log(session_persistence& persistence) : persistence_(persistence) {}

  const std::string& read_only() const override { return persistence_.read_only(); }
  bool decides_here() const override { return true; }
  std::optional<op_refusal> forward(const participant& p, boost::json::object request,
                                    std::optional<std::uint32_t> re, const std::string& kind) override;
  std::optional<op_refusal> append(level::journal_record record) override;
  std::uint64_t durable_seq() const override { return persistence_.durable_seq(); }
  void after_op(std::uint64_t op_seq, const level::level_doc& level,
                const std::optional<std::filesystem::path>& level_file) override;
  std::optional<op_refusal> new_level(std::uint64_t op_seq, const level::level_doc& level,
                                      const std::optional<std::filesystem::path>& level_file,
                                      const std::string& by) override;
  void at_stop(std::uint64_t op_seq, const level::level_doc& level,
               const std::optional<std::filesystem::path>& level_file) override;

 private:
  session_persistence& persistence_;
};

}  // namespace roomcast::server
