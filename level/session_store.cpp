#include "level/session_store.hpp"

#include <fcntl.h>
#include <unistd.h>

#include <cerrno>
#include <charconv>
#include <cstdio>
#include <system_error>
#include <utility>

#include <boost/crc.hpp>
#include <boost/json.hpp>

#include "common/durable_file.hpp"
#include "common/file_trace.hpp"
#include "common/files.hpp"
#include "level/exact_json.hpp"
#include "level/level_reader.hpp"
#include "level/level_writer.hpp"

namespace roomcast::level {
namespace {

namespace fs = std::filesystem;
namespace json = boost::json;

constexpr const char* meta_file = "session.json";
constexpr const char* snapshot_file = "snapshot.json";
constexpr const char* journal_file = "journal";
// A session's folder is the server's own, but it is read back at start:
// bound what a damaged one can make the server allocate.
constexpr std::uint64_t max_meta_bytes = 64 << 10;
constexpr std::uint64_t max_snapshot_bytes = 64 << 20;
constexpr std::uint64_t max_journal_bytes = 1ull << 30;

std::uint32_t crc32(std::string_view bytes) {
  boost::crc_32_type crc;
  crc.process_bytes(bytes.data(), bytes.size());
  return crc.checksum();
}

// A file of the session's folder, named in messages by its file name.
result<std::string> read_whole(const fs::path& file, std::uint64_t max_bytes) {
  auto text = common::read_bounded(file, max_bytes);
  if (!text) return error{file.filename().string() + ": " + text.message()};
  return text;
}

std::string string_field(const json::object& o, std::string_view key) {
  const json::value* v = o.if_contains(key);
  return v && v->is_string() ? std::string(v->get_string()) : std::string();
}

std::optional<std::uint64_t> count_field(const json::object& o, std::string_view key) {
  const json::value* v = o.if_contains(key);
  if (!v) return std::nullopt;
  if (v->is_uint64()) return v->get_uint64();
  if (v->is_int64() && v->get_int64() >= 0) return std::uint64_t(v->get_int64());
  return std::nullopt;
}

}  // namespace

result<journal_record> parse_journal_line(std::string_view line) {
  if (line.size() < 10 || line[8] != ' ') return error{"no checksum"};
  std::uint32_t want = 0;
  const auto [ptr, ec] = std::from_chars(line.data(), line.data() + 8, want, 16);
  if (ec != std::errc{} || ptr != line.data() + 8) return error{"no checksum"};
  const std::string_view body = line.substr(9);
  if (crc32(body) != want) return error{"checksum mismatch"};
  auto value = parse_json_exact(body);
  if (!value || !value->is_object()) return error{"not a JSON object"};
  json::object& o = value->as_object();
  const auto seq = count_field(o, "op_seq");
  json::value* op = o.if_contains("op");
  if (!seq || !op || !op->is_object()) return error{"no op_seq or op"};
  journal_record out;
  out.op_seq = *seq;
  out.by = string_field(o, "by");
  out.op = std::move(op->as_object());
  out.name = string_field(o, "name");
  out.step = string_field(o, "step");
  if (const auto re = count_field(o, "re"); re && *re <= UINT32_MAX) out.re = std::uint32_t(*re);
  if (const auto at = count_field(o, "at"); at && *at <= std::uint64_t(INT64_MAX))
    out.at_ms = std::int64_t(*at);
  return out;
}

std::string journal_line(const journal_record& record) {
  json::object o;
  o["op_seq"] = record.op_seq;
  o["by"] = record.by;
  o["op"] = record.op;
  if (record.re) o["re"] = *record.re;
  if (!record.name.empty()) o["name"] = record.name;
  if (record.at_ms > 0) o["at"] = record.at_ms;
  if (!record.step.empty()) o["step"] = record.step;
  const std::string body = json::serialize(o);
  char crc[9];
  std::snprintf(crc, sizeof crc, "%08x", unsigned(crc32(body)));
  std::string line;
  line.reserve(body.size() + 10);
  line.append(crc, 8).append(" ").append(body).append("\n");
  return line;
}

result<stored_session> read_session_folder(const fs::path& dir) {
  stored_session out;

  auto meta_text = read_whole(dir / meta_file, max_meta_bytes);
  if (!meta_text) return meta_text.err();
  auto meta = parse_json_exact(*meta_text);
  if (!meta || !meta->is_object()) return error{std::string(meta_file) + ": not a JSON object"};
  out.name = string_field(meta->as_object(), "session");
  out.editor_token = string_field(meta->as_object(), "editor_token");
  out.viewer_token = string_field(meta->as_object(), "viewer_token");
  if (out.name.empty() || out.editor_token.empty() || out.viewer_token.empty())
    return error{std::string(meta_file) + ": needs session, editor_token and viewer_token"};

  auto snap_text = read_whole(dir / snapshot_file, max_snapshot_bytes);
  if (!snap_text) return snap_text.err();
  if (auto snapped = parse_snapshot_text(*snap_text, snapshot_file, out); !snapped) return snapped.err();

  // The journal: whole records after the snapshot, up to the first that is not.
  std::error_code ec;
  if (!fs::exists(dir / journal_file, ec)) return out;
  auto journal = read_whole(dir / journal_file, max_journal_bytes);
  if (!journal) return journal.err();
  std::string_view rest(*journal);
  std::size_t line_no = 0;
  std::uint64_t next = out.op_seq + 1;
  while (!rest.empty()) {
    ++line_no;
    const std::size_t end = rest.find('\n');
    if (end == std::string_view::npos) {
      out.warnings.push_back("journal: the last record (line " + std::to_string(line_no) +
                             ") is cut short, dropped: " + std::to_string(rest.size()) +
                             " bytes without an end");
      break;
    }
    auto record = parse_journal_line(rest.substr(0, end));
    rest.remove_prefix(end + 1);
    if (!record) {
      const bool last = rest.empty();
      out.warnings.push_back(
          "journal: line " + std::to_string(line_no) + ": " + record.message() +
          (last ? "; the last record is dropped" : "; it and everything after it are dropped"));
      break;
    }
    if (record->op_seq < next) continue;  // already in the snapshot
    if (record->op_seq != next) {
      out.warnings.push_back("journal: line " + std::to_string(line_no) + ": op " +
                             std::to_string(record->op_seq) + " where " + std::to_string(next) +
                             " was due; it and everything after it are dropped");
      break;
    }
    ++next;
    out.records.push_back(std::move(*record));
  }
  return out;
}

replayed_session replay(stored_session stored, id_counters& ids, const edit_context& ctx) {
  replayed_session out;
  out.level = std::move(stored.level);
  out.level_file = std::move(stored.level_file);
  out.op_seq = stored.op_seq;
  out.warnings = std::move(stored.warnings);
  ids.observe(out.level);
  for (std::size_t i = 0; i < stored.records.size(); ++i) {
    journal_record& r = stored.records[i];
    const std::string name = string_field(r.op, "op");
    const auto skipped = [&](const std::string& why) {
      out.warnings.push_back("journal: op " + std::to_string(r.op_seq) + " (" + name + ") " + why +
                             "; it and " + std::to_string(stored.records.size() - i - 1) +
                             " after it are not applied");
    };
    if (name == "save_level") {
      // Records written before save_level said the name carry only the file's stem.
      out.level.name = r.op.contains("name") ? string_field(r.op, "name") : string_field(r.op, "level");
      out.level_file = string_field(r.op, "file");
    } else if (name == "load_level") {
      // A load writes a snapshot at once; a journal never holds one.
      skipped("cannot be replayed");
      break;
    } else {
      edit_result e = apply_edit(out.level, r.op, ids, ctx, true);
      if (auto* f = std::get_if<edit_failure>(&e)) {
        skipped("no longer applies: " + f->message);
        break;
      }
      out.level = std::move(std::get<applied_edit>(e).level);
    }
    out.op_seq = r.op_seq;
    ++out.replayed;
  }
  return out;
}

session_store::session_store(fs::path dir, int fd, std::uint64_t bytes)
    : dir_(std::move(dir)), fd_(fd), bytes_(bytes) {}

session_store::~session_store() {
  if (fd_ >= 0) {
    if (dirty_) common::traced_fdatasync(fd_);
    ::close(fd_);
  }
}

result<std::unique_ptr<session_store>> session_store::open(const fs::path& dir) {
  std::error_code ec;
  const bool made = fs::create_directories(dir, ec);
  if (ec) return error{"cannot make the session's folder: " + ec.message()};
  // A new folder's entry is flushed too, or a power cut could take it with
  // everything in it.
  if (made && !common::sync_folder(dir.parent_path()))
    return error{"cannot flush the state folder: " + common::errno_text(errno)};
  const fs::path file = dir / journal_file;
  const int fd = common::traced_open(file.c_str(), O_WRONLY | O_CREAT | O_APPEND | O_CLOEXEC, 0600);
  if (fd < 0) return error{std::string(journal_file) + ": cannot open: " + common::errno_text(errno)};
  const off_t end = ::lseek(fd, 0, SEEK_END);
  if (end < 0) {
    const int e = errno;
    ::close(fd);
    return error{std::string(journal_file) + ": " + common::errno_text(e)};
  }
  return std::unique_ptr<session_store>(new session_store(dir, fd, std::uint64_t(end)));
}

result<bool> session_store::write_meta(const std::string& name, const std::string& editor_token,
                                       const std::string& viewer_token) {
  json::object o{{"session", name}, {"editor_token", editor_token}, {"viewer_token", viewer_token}};
  return common::replace_file(dir_, meta_file, json::serialize(o) + "\n", 0600);
}

std::string snapshot_text(std::uint64_t op_seq, const std::optional<std::string>& level_file,
                          const level_doc& level) {
  json::object header{{"op_seq", op_seq}};
  if (level_file) header["level_file"] = *level_file;
  return json::serialize(header) + "\n" + serialize_level(level);
}

// A header line, then the level file's text.
result<bool> parse_snapshot_text(std::string_view text, const std::string& source, stored_session& out) {
  const std::size_t eol = text.find('\n');
  auto header = parse_json_exact(text.substr(0, eol));
  if (eol == std::string::npos || !header || !header->is_object()) return error{source + ": no header line"};
  const auto snap_seq = count_field(header->as_object(), "op_seq");
  if (!snap_seq) return error{source + ": the header has no op_seq"};
  out.op_seq = *snap_seq;
  out.level_file.reset();
  if (const std::string f = string_field(header->as_object(), "level_file"); !f.empty()) out.level_file = f;
  auto parsed = parse_level(text.substr(eol + 1), source);
  if (!parsed) return parsed.err();
  out.level = std::move(parsed->level);
  return true;
}

result<bool> session_store::write_snapshot(std::uint64_t op_seq, const std::optional<std::string>& level_file,
                                           const level_doc& level) {
  auto written = common::replace_file(dir_, snapshot_file, snapshot_text(op_seq, level_file, level));
  if (!written) return written;
  // Every record is in the snapshot now; those left would be skipped, but
  // the journal need not keep them.
  if (common::traced_ftruncate(fd_, 0) != 0 || common::traced_fdatasync(fd_) != 0)
    return error{std::string(journal_file) + ": cannot empty: " + common::errno_text(errno)};
  bytes_ = 0;
  records_ = 0;
  dirty_ = false;
  return true;
}

result<bool> session_store::append(const journal_record& record) {
  return append_lines(journal_line(record), 1);
}

result<bool> session_store::append_lines(std::string_view lines, std::size_t records) {
  const char* p = lines.data();
  std::size_t left = lines.size();
  while (left > 0) {
    const ssize_t n = common::traced_write(fd_, p, left);
    if (n < 0 && errno == EINTR) continue;
    if (n <= 0) {
      const int e = n < 0 ? errno : EIO;
      // Take back what part of the records got written (best effort: the
      // reader drops a partial last record anyway).
      (void)!common::traced_ftruncate(fd_, off_t(bytes_));
      return error{std::string(journal_file) + ": cannot write: " + common::errno_text(e)};
    }
    p += n;
    left -= std::size_t(n);
  }
  bytes_ += lines.size();
  records_ += records;
  dirty_ = true;
  return true;
}

result<bool> session_store::sync() {
  if (!dirty_) return true;
  if (common::traced_fdatasync(fd_) != 0)
    return error{std::string(journal_file) + ": cannot flush: " + common::errno_text(errno)};
  dirty_ = false;
  return true;
}

}  // namespace roomcast::level
