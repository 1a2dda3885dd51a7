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
// A node's presence message comes at least this often while it runs, and a
// node whose last one is older than presence_ttl is gone (it died).
constexpr milliseconds presence_heartbeat{1000};
constexpr milliseconds presence_ttl{3000};
// How often a new link made on another node is looked for.
constexpr milliseconds tokens_every{150};
// The presence stream keeps about this many messages: enough for a node
// that starts to find every other node's last one.
constexpr int presence_kept = 1000;

// KEYS: presence locks lease; ARGV: node entries lease locks. The node's
// presence message, and as the owner (ARGV[3] not empty: the lease it
// holds, checked, so that an owner that lost the session writes no locks)
// its locks, for replicas in the message and for the next owner in
// rc:{S}:locks.
constexpr const char* publish_script = R"(
if ARGV[3] ~= '' and redis.call('GET', KEYS[3]) == ARGV[3] then
  redis.call('SET', KEYS[2], ARGV[4])
  return redis.call('XADD', KEYS[1], 'MAXLEN', '~', ARGV[5], '*', 'n', ARGV[1], 'p', ARGV[2], 'l', ARGV[4])
end
return redis.call('XADD', KEYS[1], 'MAXLEN', '~', ARGV[5], '*', 'n', ARGV[1], 'p', ARGV[2])
)";

std::uint64_t stream_ms(const std::string& id) {
  std::uint64_t ms = 0;
  for (char c : id) {
    if (c < '0' || c > '9') break;
    ms = ms * 10 + std::uint64_t(c - '0');
  }
  return ms;
}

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
  publisher_ = std::thread([this] { publish(); });
}

void fleet_link::stop() {
  {
    std::lock_guard lock(mutex_);
    stopping_ = true;
  }
  wake_publisher_.notify_all();
  if (publisher_.joinable()) publisher_.join();
  if (thread_.joinable()) thread_.join();
}

void fleet_link::demote(std::uint64_t op_seq) {
  std::lock_guard lock(mutex_);
  owner_ = false;
  demoted_by_session_ = true;
  follow_from_ = op_seq;
  lease_value_.clear();
}

void fleet_link::followed_to(std::uint64_t op_seq) {
  std::lock_guard lock(mutex_);
  follow_from_ = op_seq;
}

void fleet_link::set_local_presence(std::string entries, std::string locks) {
  {
    std::lock_guard lock(mutex_);
    if (entries == local_presence_ && locks == locks_) return;
    local_presence_ = std::move(entries);
    locks_ = std::move(locks);
    publish_due_ = true;
  }
  wake_publisher_.notify_one();
}

// The publisher's thread: this node's presence (and as the owner its locks)
// to the presence stream when the strand hands over a change, at most one
// message per publish_every, and once per presence_heartbeat regardless, so
// that the other nodes know it lives. Its last message, when it stops, says
// it has nobody.
void fleet_link::publish() {
  fleet::redis_connection conn(settings_.redis, settings_.timeout);
  std::unique_lock lock(mutex_);
  auto last = clock::now() - publish_every;
  while (!stopping_) {
    wake_publisher_.wait_until(lock, last + presence_heartbeat, [&] { return stopping_ || publish_due_; });
    if (stopping_) break;
    // Changes that come within publish_every of the last message wait and
    // go together.
    if (wake_publisher_.wait_until(lock, last + publish_every, [&] { return stopping_.load(); })) break;
    const std::string entries = local_presence_, locks = locks_, lease = lease_value_;
    publish_due_ = false;
    lock.unlock();
    last = clock::now();
    auto r = conn.command({"EVAL", publish_script, "3", keys_.presence, keys_.locks, keys_.lease,
                           settings_.node, entries, lease, locks, std::to_string(presence_kept)});
    if (!r || r->is_error())
      spdlog::debug("session {}: presence not shared: {}", session_, r ? r->text : r.message());
    lock.lock();
    // Again at the next turn (a failed connection is made again then).
    if (!r || r->is_error()) publish_due_ = true;
  }
  lock.unlock();
  (void)conn.command({"XADD", keys_.presence, "MAXLEN", "~", std::to_string(presence_kept), "*", "n",
                      settings_.node, "p", "[]"});
}

// The other nodes' last presence messages before this link started: from
// the stream's end backwards, the newest of each node, aged by Redis's
// clock. Reading goes on after the newest message.
void fleet_link::catch_up_presence(fleet::redis_connection& conn) {
  auto time = conn.command({"TIME"});
  auto last = conn.command({"XREVRANGE", keys_.presence, "+", "-", "COUNT", std::to_string(presence_kept)});
  if (!time || !last || time->items.size() != 2 || last->type != fleet::redis_reply::kind::array) {
    presence_pos_ = "$";
    return;
  }
  const std::uint64_t redis_ms =
      stream_ms(time->items[0].text) * 1000 + stream_ms(time->items[1].text) / 1000;
  const auto now = clock::now();
  auto entries = fleet::stream_entries(*last);
  presence_pos_ = entries.empty() ? "0-0" : entries.front().id;
  for (const fleet::stream_entry& e : entries) {  // newest first
    const std::string* node = e.field("n");
    const std::string* p = e.field("p");
    if (!node || !p || *node == settings_.node || others_.count(*node)) continue;
    const std::uint64_t ms = stream_ms(e.id);
    const auto age = milliseconds(redis_ms > ms ? redis_ms - ms : 0);
    if (age < presence_ttl) {
      others_[*node] = {*p, now - age};
      others_changed_ = true;
    }
    if (const std::string* l = e.field("l"); l && owner_locks_.empty()) owner_locks_ = *l;
  }
}

// Presence messages of other nodes, in order: each node's last one counts.
void fleet_link::read_presence(const std::vector<fleet::stream_entry>& entries, clock::time_point now) {
  for (const fleet::stream_entry& e : entries) {
    const std::string* node = e.field("n");
    const std::string* p = e.field("p");
    if (!node || !p || *node == settings_.node) continue;
    ++presence_received_;
    node_presence& known = others_[*node];
    if (known.entries != *p) {
      known.entries = *p;
      others_changed_ = true;
    }
    known.at = now;
    if (const std::string* l = e.field("l")) owner_locks_ = *l;
  }
}

// The other nodes' participants, when they changed (a node that has not
// been heard from for presence_ttl is gone); as a replica, the owner's locks.
// Called after every read, so the list is made again only on a change.
void fleet_link::report_presence(clock::time_point now) {
  if (std::erase_if(others_, [&](const auto& o) { return now - o.second.at >= presence_ttl; }) > 0)
    others_changed_ = true;
  if (others_changed_) {
    others_changed_ = false;
    boost::json::array others;
    for (const auto& [node, known] : others_)
      if (auto parsed = level::parse_json_exact(known.entries); parsed && parsed->is_array())
        for (boost::json::value& e : parsed->as_array()) others.push_back(std::move(e));
    std::string text = boost::json::serialize(others);
    if (text != others_presence_) {
      others_presence_ = std::move(text);
      handlers_.on_presence(std::move(others));
    }
  }
  if (lease_ || owner_locks_.empty() || owner_locks_ == others_locks_) return;
  auto parsed = level::parse_json_exact(owner_locks_);
  if (!parsed || !parsed->is_object()) return;
  others_locks_ = owner_locks_;
  handlers_.on_locks(std::move(parsed->as_object()));
}

// A new link made on any node reaches this one within tokens_every.
void fleet_link::watch_tokens(fleet::session_log& log) {
  auto t = log.tokens();
  if (!t || t->version == tokens_version_) return;
  tokens_version_ = t->version;
  handlers_.on_tokens(std::move(*t));
}

void fleet_link::run() {
  fleet::redis_connection conn(settings_.redis, settings_.timeout + read_block);
  fleet::session_log log(conn, session_);
  // The outbox from now: answers for clients this node had before are moot.
  if (auto last = conn.command({"XREVRANGE", keys_.outbox(settings_.node), "+", "-", "COUNT", "1"}); last) {
    auto entries = fleet::stream_entries(*last);
    outbox_pos_ = entries.empty() ? "0-0" : entries.front().id;
  }
  catch_up_presence(conn);
  report_presence(clock::now());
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
          {
            std::lock_guard lock(mutex_);
            lease_value_.clear();
          }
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
        // The locks the last owner held go on under this one.
        auto locks = conn.command({"GET", keys_.locks});
        boost::json::object held_locks;
        if (locks && locks->type == fleet::redis_reply::kind::string)
          if (auto parsed = level::parse_json_exact(locks->text); parsed && parsed->is_object())
            held_locks = std::move(parsed->as_object());
        if (caught_up && cursor && locks && !locks->is_error()) {
          lease_ = **taken;
          inbox_pos_ = *cursor;
          renewed_at_ = now;
          next_renew_ = now + settings_.renew_every;
          owner_ = true;
          {
            std::lock_guard lock(mutex_);
            lease_value_ = lease_->value();
          }
          others_locks_.reset();
          spdlog::info("session {}: node {} owns it (epoch {}) at op {}", session_, settings_.node,
                       lease_->epoch, log_pos_);
          handlers_.on_owner(*lease_, log_pos_, std::move(held_locks));
        } else {
          (void)log.release(**taken);  // try again in a while
        }
      }
    }
    if (clock::now() >= next_tokens_) {
      next_tokens_ = clock::now() + tokens_every;
      watch_tokens(log);
    }
    read_streams(conn, lease_.has_value());
    report_presence(clock::now());
  }
  if (lease_) (void)log.release(*lease_);
}

// One XREAD of the streams this role follows, blocking a short while.
void fleet_link::read_streams(fleet::redis_connection& reader, bool as_owner) {
  const std::string first = as_owner ? keys_.inbox : keys_.log;
  const std::string first_pos = as_owner ? inbox_pos_ : std::to_string(log_pos_) + "-0";
  auto r =
      reader.command({"XREAD", "COUNT", "500", "BLOCK", std::to_string(read_block.count()), "STREAMS", first,
                      keys_.outbox(settings_.node), keys_.presence, first_pos, outbox_pos_, presence_pos_});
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
    if (key == keys_.presence) {
      presence_pos_ = entries.back().id;
      read_presence(entries, clock::now());
    } else if (key == keys_.outbox(settings_.node)) {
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
