#pragma once

#include <atomic>
#include <chrono>
#include <condition_variable>
#include <cstdint>
#include <functional>
#include <map>
#include <mutex>
#include <optional>
#include <string>
#include <thread>
#include <vector>

#include <boost/json/array.hpp>

#include "server/fleet/redis.hpp"
#include "server/fleet/session_log.hpp"

namespace roomcast::server {

// Where a node finds the fleet's shared state, and who it is.
struct fleet_settings {
  fleet::redis_address redis;
  std::string node;                             // this node's id
  std::chrono::milliseconds timeout{1000};      // per Redis reply
  std::chrono::milliseconds renew_every{1000};  // the owner's lease renewal
  std::chrono::milliseconds try_every{500};     // a replica's look at a free lease
};

// One session's tie to the fleet on one node: a follower thread on a Redis
// connection of its own that holds or waits for the session's lease, and
// reads what this node must act on: as the owner, the inbox of edits from
// other nodes; as a replica, the op log; either way, this node's outbox and
// every node's presence. What it reads goes to the handlers, which post it
// to the session's strand. A publisher thread, on a third connection, sends
// this node's presence (and, as the owner, the session's edit locks) to the
// presence stream as soon as the strand hands it over. The strand writes
// (appends, inbox and outbox entries) on writer(), a connection used from
// the strand only.
class fleet_link {
 public:
  struct handlers {
    // The lease is ours from now on: the log was read up to `op_seq` (the
    // records before went to on_records first); `locks` are the edit locks
    // the last owner held ({"<client>":["m3",...]}), which go on.
    std::function<void(fleet::lease, std::uint64_t op_seq, boost::json::object locks)> on_owner;
    // The lease was lost (another node owns the session, or it lapsed).
    std::function<void()> on_demoted;
    std::function<void(std::vector<level::journal_record>)> on_records;
    std::function<void(std::vector<fleet::inbox_entry>)> on_inbox;
    std::function<void(std::vector<fleet::outbox_entry>)> on_outbox;
    // The participants of the other nodes changed (their presence entries).
    std::function<void(boost::json::array)> on_presence;
    // The session's tokens in Redis have a new version (a link was
    // regenerated, on any node).
    std::function<void(fleet::link_tokens)> on_tokens;
    // A replica's view of the owner's edit locks changed (what the owner
    // published last).
    std::function<void(boost::json::object)> on_locks;
  };

  fleet_link(fleet_settings settings, std::string session, std::uint64_t op_seq, handlers h);
  ~fleet_link();  // stops the thread (and lets the lease go, when held)
  fleet_link(const fleet_link&) = delete;
  fleet_link& operator=(const fleet_link&) = delete;

  void start();
  void stop();

  const fleet_settings& settings() const { return settings_; }
  fleet::session_log& writer() { return writer_log_; }
  // The session gave up ownership (a write was fenced): follow the log from op_seq.
  void demote(std::uint64_t op_seq);
  // The session reloaded to op_seq (a gap in the log): follow from there.
  void followed_to(std::uint64_t op_seq);
  bool owner() const { return owner_.load(); }
  // This node's participants' presence entries (a JSON array) and, as the
  // owner, the session's edit locks (a JSON object, {"<client>":[ids]}),
  // which the publisher sends to the other nodes at once (at most one
  // message per publish_every, and once a second while nothing changes).
  void set_local_presence(std::string entries, std::string locks);
  // How many presence messages of other nodes the link has read.
  std::uint64_t presence_received() const { return presence_received_.load(); }

  static constexpr std::chrono::milliseconds publish_every{25};

 private:
  void run();
  void publish();
  void read_streams(fleet::redis_connection& reader, bool as_owner);
  void read_presence(const std::vector<fleet::stream_entry>& entries,
                     std::chrono::steady_clock::time_point now);
  void catch_up_presence(fleet::redis_connection& conn);
  void report_presence(std::chrono::steady_clock::time_point now);
  void watch_tokens(fleet::session_log& log);

  fleet_settings settings_;
  std::string session_;
  fleet::session_keys keys_;
  handlers handlers_;
  fleet::redis_connection writer_conn_;
  fleet::session_log writer_log_;

  std::thread thread_;
  std::atomic<bool> stopping_{false};
  std::atomic<bool> owner_{false};
  std::mutex mutex_;                          // guards what the strand hands the threads:
  std::optional<std::uint64_t> follow_from_;  // a new log position
  bool demoted_by_session_ = false;
  std::string local_presence_ = "[]";
  std::string locks_ = "{}";
  bool publish_due_ = true;
  std::string lease_value_;  // the lease, while held: the publisher writes the locks under it
  std::condition_variable wake_publisher_;
  std::thread publisher_;
  std::atomic<std::uint64_t> presence_received_{0};

  // The thread's own.
  std::optional<fleet::lease> lease_;
  std::uint64_t log_pos_ = 0;
  std::string inbox_pos_ = "0-0";
  std::string outbox_pos_ = "$";
  std::chrono::steady_clock::time_point next_renew_{}, next_try_{}, renewed_at_{}, next_tokens_{};
  // The other nodes' last presence messages: their entries and when they came.
  struct node_presence {
    std::string entries;
    std::chrono::steady_clock::time_point at{};
  };
  std::map<std::string, node_presence> others_;
  bool others_changed_ = false;  // since report_presence last made the list
  std::string presence_pos_ = "$";
  std::string others_presence_ = "[]";           // what on_presence was last given
  std::optional<std::uint64_t> tokens_version_;  // what on_tokens was last given
  std::string owner_locks_;                      // the locks the owner published last
  std::optional<std::string> others_locks_;      // what on_locks was last given, as a replica
};

}  // namespace roomcast::server
