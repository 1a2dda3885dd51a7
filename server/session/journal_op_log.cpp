#include "server/session/journal_op_log.hpp"

namespace roomcast::server {

// Nothing to forward to: this node decides (decides_here()).
std::optional<op_refusal> journal_op_log::forward(const participant&, boost::json::object,
                                                  std::optional<std::uint32_t>, const std::string&) {
  return op_refusal{error_kind::internal, "this session decides its own ops"};
}

std::optional<op_refusal> journal_op_log::append(level::journal_record record) {
  // The journal keeps no client's seq: after a restart nobody waits for an answer.
  record.re.reset();
  if (!persistence_.append(record)) return op_refusal{error_kind::read_only, persistence_.read_only()};
  return std::nullopt;
}

void journal_op_log::after_op(std::uint64_t op_seq, const level::level_doc& level,
                              const std::optional<std::filesystem::path>& level_file) {
  persistence_.after_op(op_seq, level, level_file);
}

std::optional<op_refusal> journal_op_log::new_level(std::uint64_t op_seq, const level::level_doc& level,
                                                    const std::optional<std::filesystem::path>& level_file,
                                                    const std::string&) {
  if (!persistence_.write_snapshot(op_seq, level, level_file))
    return op_refusal{error_kind::read_only, persistence_.read_only()};
  return std::nullopt;
}

void journal_op_log::at_stop(std::uint64_t op_seq, const level::level_doc& level,
                             const std::optional<std::filesystem::path>& level_file) {
  persistence_.at_stop(op_seq, level, level_file);
}

}  // namespace roomcast::server
