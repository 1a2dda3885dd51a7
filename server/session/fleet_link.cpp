#include "server/session/fleet_link.hpp"

#include <spdlog/spdlog.h>
#include <boost/json.hpp>

#include "level/exact_json.hpp"

namespace roomcast::server {
namespace {

using clock = std::chrono::steady_clock;
using std::chrono::milliseconds;

// How long one XREAD waits for news before the lease is looked at again.
constexpr milliseconds read_block{200};
// How often the nodes' participants are shared, and how long an entry
// outlives a node that stopped writing it.
constexpr milliseconds presence_every{150};
constexpr milliseconds presence_ttl{3000};

}  // namespace

fleet_link::fleet_link(fleet_settings settings, std::string session, std::uint64_t op_seq, handlers h)
    : settings_(std::move(settings)),
      session_(std::move(session)),
      keys_(session_),
      handlers_(std::move(h)),
      writer_conn_(settings_.redis, settings_.timeout),
      writer_log_(writer_conn_, session_),
      log_pos_(op_seq) {}

fleet_link::~fleet_link() {
  stop();
}

void fleet_link::start() {
  thread_ = std::thread([this] { run(); });
}

void fleet_link::stop() {
  stopping_ = true;
  if (thread_.joinable()) thread_.join();
}

void fleet_link::demote(std::uint64_t op_seq) {
  std::lock_guard lock(mutex_);
  owner_ = false;
  demoted_by_session_ = true;
  follow_from_ = op_seq;
}

void fleet_link::followed_to(std::uint64_t op_seq) {
  std::lock_guard lock(mutex_);
  follow_from_ = op_seq;
}

void fleet_link::set_local_presence(std::string entries) {
  std::lock_guard lock(mutex_);
  local_presence_ = std::move(entries);
}

// Writes this node's participants and reads the other nodes'.
void fleet_link::share_presence(fleet::redis_connection& conn) {
  std::string mine;
  {
    std::lock_guard lock(mutex_);
    mine = local_presence_;
  }
  const std::string key = keys_.presence(settings_.node);
  if (mine == "[]")
    (void)conn.command({"DEL", key});
  else
    (void)conn.command({"SET", key, mine, "PX", std::to_string(presence_ttl.count())});
  (void)conn.command({"SADD", keys_.nodes, settings_.node});
  auto nodes = conn.command({"SMEMBERS", keys_.nodes});
  if (!nodes || nodes->type != fleet::redis_reply::kind::array) return;
  boost::json::array others;
  for (const fleet::redis_reply& n : nodes->items) {
    if (n.text == settings_.node) continue;
    auto entries = conn.command({"GET", keys_.presence(n.text)});
    if (!entries || entries->type != fleet::redis_reply::kind::string) continue;
    auto parsed = level::parse_json_exact(entries->text);
    if (!parsed || !parsed->is_array()) continue;
    for (boost::json::value& e : parsed->as_array()) others.push_back(std::move(e));
  }
  std::string text = boost::json::serialize(others);
  if (text == others_presence_) return;
  others_presence_ = std::move(text);
  handlers_.on_presence(std::move(others));
}

// A new link made on any node reaches this one within presence_every.
void fleet_link::watch_tokens(fleet::session_log& log) {
  auto t = log.tokens();
  if (!t || t->version == tokens_version_) return;
  tokens_version_ = t->version;
  handlers_.on_tokens(std::move(*t));
}

void fleet_link::set_remote_locks(std::string locks) {
  std::lock_guard lock(mutex_);
  remote_locks_ = std::move(locks);
}

// The owner writes the locks it holds for other nodes' participants; a
// replica reads them, for its own participants.
void fleet_link::share_locks(fleet::redis_connection& conn) {
  if (lease_) {
    std::string table;
    {
      std::lock_guard lock(mutex_);
      table = remote_locks_;
    }
    (void)conn.command({"SET", keys_.locks, table, "PX", std::to_string(presence_ttl.count())});
    others_locks_.reset();
    return;
  }
  auto r = conn.command({"GET", keys_.locks});
  if (!r || r->is_error()) return;
  const std::string text = r->type == fleet::redis_reply::kind::string ? r->text : "{}";
  if (text == others_locks_) return;
  auto parsed = level::parse_json_exact(text);
  if (!parsed || !parsed->is_object()) return;
  others_locks_ = text;
  handlers_.on_locks(std::move(parsed->as_object()));
}

void fleet_link::run() {
  fleet::redis_connection conn(settings_.redis, settings_.timeout + read_block);
  fleet::session_log log(conn, session_);
  // The outbox from now: answers for clients this node had before are moot.
  if (auto last = conn.command({"XREVRANGE", keys_.outbox(settings_.node), "+", "-", "COUNT", "1"}); last) {
    auto entries = fleet::stream_entries(*last);
    outbox_pos_ = entries.empty() ? "0-0" : entries.front().id;
  }
  while (!stopping_) {
    {
      std::lock_guard lock(mutex_);
      if (demoted_by_session_) {
        demoted_by_session_ = false;
        lease_.reset();
      }
      if (follow_from_) log_pos_ = std::max(log_pos_, *follow_from_), follow_from_.reset();
    }
    const auto now = clock::now();
    if (lease_) {
      if (now >= next_renew_) {
        auto renewed = log.renew(*lease_);
        next_renew_ = now + settings_.renew_every;
        if (renewed && *renewed) {
          renewed_at_ = now;
        } else if ((renewed && !*renewed) || now - renewed_at_ >= fleet::lease_ttl) {
          // Lost, or not renewed for as long as it lasts: another node may own it now.
          spdlog::warn("session {}: node {} no longer owns it ({})", session_, settings_.node,
                       renewed ? "the lease is someone else's" : renewed.message());
          lease_.reset();
          owner_ = false;
          handlers_.on_demoted();
          continue;
        }
      }
    } else if (now >= next_try_) {
      next_try_ = now + settings_.try_every;
      auto taken = log.acquire(settings_.node);
      if (taken && *taken) {
        // Read the log to its end first: every op the last owner wrote.
        bool caught_up = true;
        for (;;) {
          auto more = log.read_after(log_pos_, 1000);
          if (!more) {
            caught_up = false;
            break;
          }
          if (more->empty()) break;
          log_pos_ = more->back().op_seq;
          handlers_.on_records(std::move(*more));
        }
        auto cursor = log.cursor();
        if (caught_up && cursor) {
          lease_ = **taken;
          inbox_pos_ = *cursor;
          renewed_at_ = now;
          next_renew_ = now + settings_.renew_every;
          owner_ = true;
          spdlog::info("session {}: node {} owns it (epoch {}) at op {}", session_, settings_.node,
                       lease_->epoch, log_pos_);
          handlers_.on_owner(*lease_, log_pos_);
        } else {
          (void)log.release(**taken);  // try again in a while
        }
      }
    }
    if (clock::now() >= next_presence_) {
      next_presence_ = clock::now() + presence_every;
      share_presence(conn);
      watch_tokens(log);
      share_locks(conn);
    }
    read_streams(conn, lease_.has_value());
  }
  (void)conn.command({"DEL", keys_.presence(settings_.node)});
  if (lease_) (void)log.release(*lease_);
}

// One XREAD of the streams this role follows, blocking a short while.
void fleet_link::read_streams(fleet::redis_connection& reader, bool as_owner) {
  const std::string first = as_owner ? keys_.inbox : keys_.log;
  const std::string first_pos = as_owner ? inbox_pos_ : std::to_string(log_pos_) + "-0";
  auto r = reader.command({"XREAD", "COUNT", "500", "BLOCK", std::to_string(read_block.count()), "STREAMS",
                           first, keys_.outbox(settings_.node), first_pos, outbox_pos_});
  if (!r) {
    std::this_thread::sleep_for(read_block);  // Redis is down: look again in a while
    return;
  }
  if (r->is_nil() || r->type != fleet::redis_reply::kind::array) return;
  for (const fleet::redis_reply& stream : r->items) {
    if (stream.items.size() != 2) continue;
    const std::string& key = stream.items[0].text;
    auto entries = fleet::stream_entries(stream.items[1]);
    if (entries.empty()) continue;
    if (key == keys_.outbox(settings_.node)) {
      outbox_pos_ = entries.back().id;
      std::vector<fleet::outbox_entry> out;
      for (const auto& e : entries) out.push_back(fleet::parse_outbox(e));
      handlers_.on_outbox(std::move(out));
    } else if (as_owner) {
      inbox_pos_ = entries.back().id;
      std::vector<fleet::inbox_entry> in;
      for (const auto& e : entries) {
        auto parsed = fleet::parse_inbox(e);
        if (parsed)
          in.push_back(std::move(*parsed));
        else
          spdlog::warn("session {}: {}", session_, parsed.message());
      }
      handlers_.on_inbox(std::move(in));
    } else {
      std::vector<level::journal_record> records;
      for (const auto& e : entries) {
        auto record = fleet::parse_record(e);
        if (!record) {
          spdlog::warn("session {}: {}", session_, record.message());
          continue;
        }
        records.push_back(std::move(*record));
      }
      if (!records.empty()) log_pos_ = records.back().op_seq;
      handlers_.on_records(std::move(records));
    }
  }
}

}  // namespace roomcast::server
