#include "server/session/fleet_op_log.hpp"

#include <algorithm>

#include <spdlog/spdlog.h>

#include "server/session/participants.hpp"

namespace roomcast::server {
namespace {

// Ops between the owner's snapshots: a node that comes cold reads one
// snapshot and at most this many ops.
constexpr std::uint64_t snapshot_every = 1000;

}  // namespace

fleet_op_log::fleet_op_log(std::unique_ptr<fleet_link> link, std::string session,
                           std::filesystem::path levels_root, std::uint64_t op_seq, host h)
    : link_(std::move(link)),
      session_(std::move(session)),
      levels_root_(std::move(levels_root)),
      host_(std::move(h)),
      snapshot_seq_(op_seq) {}

// Redis is the journal of record; nothing here turns editing off.
const std::string& fleet_op_log::read_only() const {
  static const std::string on;
  return on;
}

// A replica's participants' edits and locks: to the owner's inbox; `applied`
// (or an error from the owner) comes back through the log (or this node's
// outbox), what the owner holds in rc:{S}:locks.
std::optional<op_refusal> fleet_op_log::forward(const participant& p, boost::json::object request,
                                                std::optional<std::uint32_t> re, const std::string& kind) {
  auto pushed =
      link_->writer().push_inbox({"", link_->settings().node, p.id, p.name, std::move(request), re, kind});
  if (pushed) return std::nullopt;
  if (kind.empty())
    return op_refusal{error_kind::unavailable,
                      "the edit cannot reach session " + session_ + "'s owner (" + pushed.message() + ")"};
  return op_refusal{error_kind::unavailable, kind + ": the request cannot reach session " + session_ +
                                                 "'s owner (" + pushed.message() + ")"};
}

// The owner's journal: the op appended to the log, fenced by the lease.
std::optional<op_refusal> fleet_op_log::append(level::journal_record record) {
  if (!lease_)
    return op_refusal{error_kind::unavailable,
                      "session " + session_ + " has no owner at the moment; send it again"};
  const std::uint64_t before = record.op_seq - 1;
  auto r = link_->writer().append(*lease_, record, inbox_id_);
  if (!r)
    // Whether it reached the log is not known: the log says, when it is read.
    return op_refusal{error_kind::unavailable,
                      "the fleet's shared state did not answer (" + r.message() +
                          "); the edit may not have been applied: if it was, it comes back as applied"};
  if (*r == fleet::refusal::fenced) {
    host_.lost("another node owns it now");
    return op_refusal{error_kind::unavailable,
                      "this node no longer owns session " + session_ + "; send it again"};
  }
  if (*r == fleet::refusal::out_of_order) {
    // The log has ops this node does not (an append that timed out got
    // there after all): take them, as a replica, then the sender may try again.
    if (auto more = link_->writer().read_after(before, 1000); more) {
      const auto held = lease_;
      lease_.reset();
      for (const auto& rec : *more) host_.apply_logged(rec);
      lease_ = held;
    }
    return op_refusal{error_kind::unavailable, "the session moved on meanwhile; send it again"};
  }
  return std::nullopt;
}

void fleet_op_log::after_op(std::uint64_t op_seq, const level::level_doc& level,
                            const std::optional<std::filesystem::path>& level_file) {
  if (lease_) snapshot_if_due(op_seq, level, level_file);
}

void fleet_op_log::snapshot_if_due(std::uint64_t op_seq, const level::level_doc& level,
                                   const std::optional<std::filesystem::path>& level_file) {
  if (op_seq - snapshot_seq_ < snapshot_every) return;
  const std::string text = level::snapshot_text(op_seq, relative_level_file(level_file), level);
  auto r = link_->writer().snapshot(*lease_, op_seq, text);
  if (r && *r == fleet::refusal::none)
    snapshot_seq_ = op_seq;
  else
    spdlog::warn("session {}: the snapshot at op {} was not written ({})", session_, op_seq,
                 r ? "refused" : r.message());
}

std::optional<op_refusal> fleet_op_log::new_level(std::uint64_t op_seq, const level::level_doc& level,
                                                  const std::optional<std::filesystem::path>& level_file,
                                                  const std::string& by) {
  if (!lease_)
    return op_refusal{error_kind::unavailable,
                      "session " + session_ + " has no owner at the moment; send it again"};
  const std::string text = level::snapshot_text(op_seq, relative_level_file(level_file), level);
  auto r = link_->writer().load_level(*lease_, op_seq, text, by);
  if (!r || *r != fleet::refusal::none) {
    if (r && *r == fleet::refusal::fenced) host_.lost("another node owns it now");
    return op_refusal{error_kind::unavailable,
                      "the new level could not be written to the fleet's shared state (" +
                          (r ? std::string("refused") : r.message()) + ")"};
  }
  snapshot_seq_ = op_seq;
  return std::nullopt;
}

void fleet_op_log::at_stop(std::uint64_t op_seq, const level::level_doc& level,
                           const std::optional<std::filesystem::path>& level_file) {
  if (lease_ && op_seq > snapshot_seq_)
    (void)link_->writer().snapshot(*lease_, op_seq,
                                   level::snapshot_text(op_seq, relative_level_file(level_file), level));
  link_->stop();  // lets the lease go
}

void fleet_op_log::own(fleet::lease held, std::uint64_t op_seq) {
  lease_ = held;
  snapshot_seq_ = std::min(snapshot_seq_, op_seq);
}

void fleet_op_log::disown(std::uint64_t op_seq) {
  lease_.reset();
  link_->demote(op_seq);
}

void fleet_op_log::answer(const std::string& node, const std::string& client, const std::string& message) {
  auto sent = link_->writer().push_outbox(node, {"", client, message}, inbox_id_);
  if (!sent) spdlog::warn("session {}: an answer to {} is lost: {}", session_, client, sent.message());
}

std::optional<std::string> fleet_op_log::relative_level_file(
    const std::optional<std::filesystem::path>& file) const {
  if (!file) return std::nullopt;
  return file->lexically_relative(levels_root_).generic_string();
}

}  // namespace roomcast::server
