#include "server/session/session_persistence.hpp"

#include <algorithm>

namespace roomcast::server {

session_persistence::session_persistence(std::string session, std::filesystem::path levels_root,
                                         off_handler on_off)
    : session_(std::move(session)), levels_root_(std::move(levels_root)), on_off_(std::move(on_off)) {}

void session_persistence::attach(std::unique_ptr<level::session_store> store, std::size_t snapshot_every,
                                 const std::string& failure, std::uint64_t op_seq, flushed_handler flushed) {
  snapshot_every_ = std::max<std::size_t>(1, snapshot_every);
  durable_ = op_seq;
  records_ = 0;
  if (!store) return turn_off(failure);
  flusher_ = std::make_unique<journal_flusher>(std::move(store), op_seq, std::move(flushed));
}

bool session_persistence::append(const level::journal_record& record) {
  if (!read_only_.empty()) return false;
  if (!flusher_) return true;
  flusher_->append(record);
  ++records_;
  return true;
}

void session_persistence::after_op(std::uint64_t op_seq, const level::level_doc& level,
                                   const std::optional<std::filesystem::path>& level_file) {
  if (flusher_ && records_ >= snapshot_every_) write_snapshot(op_seq, level, level_file);
}

bool session_persistence::write_snapshot(std::uint64_t op_seq, const level::level_doc& level,
                                         const std::optional<std::filesystem::path>& level_file) {
  if (!read_only_.empty()) return false;
  if (!flusher_) return true;
  std::optional<std::string> file;
  if (level_file) file = level_file->lexically_relative(levels_root_).generic_string();
  flusher_->snapshot(op_seq, std::move(file), level);
  records_ = 0;
  return true;
}

void session_persistence::at_stop(std::uint64_t op_seq, const level::level_doc& level,
                                  const std::optional<std::filesystem::path>& level_file) {
  if (flusher_ && read_only_.empty() && records_ > 0) write_snapshot(op_seq, level, level_file);
  drain();
}

void session_persistence::drain() {
  if (!flusher_) return;
  flusher_->drain();
  flushed(flusher_->durable(), flusher_->error());
}

void session_persistence::flushed(std::uint64_t durable, const std::string& error) {
  durable_ = std::max(durable_, durable);
  if (!error.empty()) turn_off(error);
}

result<bool> session_persistence::write_meta(const std::string& editor_token,
                                             const std::string& viewer_token) {
  if (!flusher_) return true;
  return flusher_->store().write_meta(session_, editor_token, viewer_token);
}

void session_persistence::turn_off(const std::string& why) {
  if (!read_only_.empty()) return;
  read_only_ = "editing is off in session " + session_ + ": its state cannot be saved (" + why +
               "); every edit announced as applied is kept; a viewer's tour goes on";
  if (on_off_) on_off_(read_only_);
}

}  // namespace roomcast::server
