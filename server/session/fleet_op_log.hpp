#pragma once

#include <functional>
#include <memory>

#include "server/session/fleet_link.hpp"
#include "server/session/op_log.hpp"

namespace roomcast::server {

// The op log of a session in fleet mode (docs/scale-out.md): the session's
// log in Redis, written only under its lease. While this node holds the
// lease it decides the session's ops and appends them, fenced by the lease;
// otherwise it is a replica, whose participants' requests go to the owner's
// inbox. It owns the session's fleet_link. Lives as long as its session,
// used on the session's strand only.
class fleet_op_log final : public op_log {
 public:
  // What the log needs of its session.
  struct host {
    // A write was fenced: another node owns the session now (`why`).
    std::function<void(const std::string& why)> lost;
    // An op the log holds and this node has not applied (an append that
    // timed out got there after all), to apply as a replica does.
    std::function<void(const level::journal_record&)> apply_logged;
  };

  // The session `session`, at op op_seq in Redis; its level files are
  // named relative to `levels_root`.
  fleet_op_log(std::unique_ptr<fleet_link> link, std::string session, std::filesystem::path levels_root,
               std::uint64_t op_seq, host h);

  const std::string& read_only() const override;
  bool decides_here() const override { return lease_.has_value(); }
  std::optional<op_refusal> forward(const participant& p, boost::json::object request,
                                    std::optional<std::uint32_t> re, const std::string& kind) override;
  std::optional<op_refusal> append(level::journal_record record) override;
  void after_op(std::uint64_t op_seq, const level::level_doc& level,
                const std::optional<std::filesystem::path>& level_file) override;
  std::optional<op_refusal> new_level(std::uint64_t op_seq, const level::level_doc& level,
                                      const std::optional<std::filesystem::path>& level_file,
                                      const std::string& by) override;
  void at_stop(std::uint64_t op_seq, const level::level_doc& level,
               const std::optional<std::filesystem::path>& level_file) override;

  fleet_link& link() { return *link_; }
  // Whether this node holds the lease (owns the session).
  bool owner() const { return lease_.has_value(); }
  // The lease is this node's from now on; the session is at op_seq.
  void own(fleet::lease held, std::uint64_t op_seq);
  // The lease is gone; the link follows the log from op_seq.
  void disown(std::uint64_t op_seq);
  // The owner handles the inbox entry `id` (empty: none any more): what it
  // writes meanwhile moves the inbox cursor past it.
  void handling_inbox(std::string id) { inbox_id_ = std::move(id); }
  // Sends `message` to `client` of another node, as the answer to the
  // inbox entry being handled.
  void answer(const std::string& node, const std::string& client, const std::string& message);
  // A level file as the shared state names it: relative to the levels folder.
  std::optional<std::string> relative_level_file(const std::optional<std::filesystem::path>& file) const;

 private:
  void snapshot_if_due(std::uint64_t op_seq, const level::level_doc& level,
                       const std::optional<std::filesystem::path>& level_file);

  std::unique_ptr<fleet_link> link_;
  std::string session_;
  std::filesystem::path levels_root_;
  host host_;
  std::optional<fleet::lease> lease_;  // while this node owns the session
  std::string inbox_id_;               // the inbox entry being handled, if any
  std::uint64_t snapshot_seq_ = 0;     // the op of the last snapshot in Redis
};

}  // namespace roomcast::server
