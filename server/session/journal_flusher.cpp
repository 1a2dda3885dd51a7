#include "server/session/journal_flusher.hpp"

#include <algorithm>
#include <utility>

namespace roomcast::server {

journal_flusher::journal_flusher(std::unique_ptr<level::session_store> store, std::uint64_t durable,
                                 flushed_handler flushed)
    : store_(std::move(store)), flushed_(std::move(flushed)), durable_(durable), thread_([this] { run(); }) {}

journal_flusher::~journal_flusher() {
  {
    std::lock_guard lock(mutex_);
    stopping_ = true;
  }
  wake_.notify_one();
  thread_.join();
}

void journal_flusher::append(level::journal_record record) {
  {
    std::lock_guard lock(mutex_);
    const std::uint64_t seq = record.op_seq;
    queue_.push_back(job{seq, std::move(record), std::nullopt});
  }
  wake_.notify_one();
}

void journal_flusher::snapshot(std::uint64_t op_seq, std::optional<std::string> level_file,
                               level::level_doc level) {
  {
    std::lock_guard lock(mutex_);
    queue_.push_back(job{op_seq, std::nullopt, snapshot_job{std::move(level_file), std::move(level)}});
  }
  wake_.notify_one();
}

void journal_flusher::drain() {
  std::unique_lock lock(mutex_);
  idle_.wait(lock, [&] { return queue_.empty() && !busy_; });
}

std::uint64_t journal_flusher::durable() const {
  std::lock_guard lock(mutex_);
  return durable_;
}

std::string journal_flusher::error() const {
  std::lock_guard lock(mutex_);
  return error_;
}

void journal_flusher::run() {
  std::unique_lock lock(mutex_);
  for (;;) {
    wake_.wait(lock, [&] { return stopping_ || !queue_.empty(); });
    if (queue_.empty()) return;  // stopping, and everything is written
    std::vector<job> batch;
    batch.swap(queue_);
    busy_ = true;
    std::string failed = error_;
    lock.unlock();
    // After a refusal nothing more is written: a record after a gap would
    // not be read back anyway.
    if (failed.empty()) failed = write_batch(batch);
    const std::uint64_t last = batch.back().op_seq;
    lock.lock();
    if (failed.empty()) durable_ = std::max(durable_, last);
    error_ = failed;
    const std::uint64_t durable = durable_;
    lock.unlock();
    if (flushed_) flushed_(durable, failed);
    lock.lock();
    busy_ = false;
    if (queue_.empty()) idle_.notify_all();
  }
}

std::string journal_flusher::write_batch(std::vector<job>& batch) {
  std::string lines;
  std::size_t count = 0;
  const auto write_lines = [&]() -> std::string {
    if (count == 0) return {};
    auto written = store_->append_lines(lines, count);
    lines.clear();
    count = 0;
    return written ? std::string() : written.message();
  };
  for (job& j : batch) {
    if (j.record) {
      lines += level::journal_line(*j.record);
      ++count;
      continue;
    }
    if (auto e = write_lines(); !e.empty()) return e;
    auto written = store_->write_snapshot(j.op_seq, j.snapshot->level_file, j.snapshot->level);
    if (!written) return "the snapshot cannot be written: " + written.message();
  }
  if (auto e = write_lines(); !e.empty()) return e;
  auto synced = store_->sync();
  return synced ? std::string() : synced.message();
}

}  // namespace roomcast::server
