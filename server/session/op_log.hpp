#pragma once

#include <cstdint>
#include <filesystem>
#include <limits>
#include <optional>
#include <string>

#include <boost/json/object.hpp>

#include "level/level.hpp"
#include "level/session_store.hpp"
#include "server/session/protocol.hpp"

namespace roomcast::server {

struct participant;

// Why an op did not go ahead: what its sender is told.
struct op_refusal {
  error_kind kind = error_kind::internal;
  std::string message;
};

// Where a session commits its ops: the local journal (journal_op_log) or,
// in fleet mode, the log in Redis under the session's lease (fleet_op_log).
// The edit pipeline commits through this and knows nothing of either. Lives
// as long as its session; used on the session's strand only.
class op_log {
 public:
  virtual ~op_log() = default;

  // Why editing is off; empty while it is on.
  virtual const std::string& read_only() const = 0;
  // Whether this node decides the session's ops. A fleet replica does not:
  // it forwards its participants' requests to the owner.
  virtual bool decides_here() const = 0;
  // Sends p's request to the node that decides (only when decides_here() is
  // false): an edit when `kind` is empty, else a "lock" or an "unlock" with
  // its "ids". What is decided comes back by the log or as an answer.
  virtual std::optional<op_refusal> forward(const participant& p, boost::json::object request,
                                            std::optional<std::uint32_t> re, const std::string& kind) = 0;
  // Commits `record`, the session's next op; refused, it is not committed
  // and the session must not apply it. Accepted, it may reach the disk only
  // later: see durable_seq().
  virtual std::optional<op_refusal> append(level::journal_record record) = 0;
  // The last op that is committed for good (on the disk), which may be
  // announced; ops after it are announced once it passes them. A log that
  // commits an op within append() holds them all.
  virtual std::uint64_t durable_seq() const { return std::numeric_limits<std::uint64_t>::max(); }
  // Op op_seq is the session's now: a snapshot, when one is due.
  virtual void after_op(std::uint64_t op_seq, const level::level_doc& level,
                        const std::optional<std::filesystem::path>& level_file) = 0;
  // A new level, op op_seq made by `by`: the log holds ops, not levels, so
  // it starts again from a snapshot of it.
  virtual std::optional<op_refusal> new_level(std::uint64_t op_seq, const level::level_doc& level,
                                              const std::optional<std::filesystem::path>& level_file,
                                              const std::string& by) = 0;
  // The session stops at op_seq: what it holds is written for the next start.
  virtual void at_stop(std::uint64_t op_seq, const level::level_doc& level,
                       const std::optional<std::filesystem::path>& level_file) = 0;
};

}  // namespace roomcast::server
