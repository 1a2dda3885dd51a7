#pragma once

#include <chrono>
#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include <boost/json/object.hpp>

#include "common/result.hpp"
#include "level/session_store.hpp"
#include "server/fleet/redis.hpp"

namespace roomcast::fleet {

// A session's keys in Redis, all under one hash tag so that a session stays
// in one Redis Cluster slot (docs/scale-out.md "Keys"):
//
//   rc:{S}:meta       hash: name, editor_token, viewer_token, clock (ms),
//                     links (how many times a link was regenerated)
//   rc:{S}:snap       the level at some op number: {"op_seq","level_file","level"}
//   rc:{S}:seq        the number of the last op in the log
//   rc:{S}:log        stream: op N is entry "N-0", field r = a journal record
//   rc:{S}:lease      "<node>/<epoch>" while a node owns the session
//   rc:{S}:epoch      counter: each new owner's epoch
//   rc:{S}:inbox      stream: edits made on other nodes, for the owner
//   rc:{S}:cursor     the last inbox entry the owner handled
//   rc:{S}:out:<node> stream: the owner's answers to a node's clients
//   rc:{S}:presence   stream: each node's participants (field n the node, p
//                     their presence entries) when they change and once a
//                     second; the owner's also the edit locks (field l)
//   rc:{S}:locks      the owner's edit locks, {"<client>":["m3",...]}, for the next owner
//
// and one set for the fleet, rc:sessions, of every session's name.
struct session_keys {
  explicit session_keys(const std::string& session);
  std::string meta, snap, seq, log, lease, epoch, inbox, cursor;
  std::string outbox(const std::string& node) const;
  std::string presence;  // stream: every node's participants
  std::string locks;     // {"<client>":["m3",...]}: the locks the owner holds
};
inline const std::string sessions_key = "rc:sessions";

// Who holds a session: a node and the epoch it was given, as "<node>/<epoch>".
struct lease {
  std::string node;
  std::uint64_t epoch = 0;
  std::string value() const { return node + "/" + std::to_string(epoch); }
};
constexpr auto lease_ttl = std::chrono::milliseconds(3000);

// What the log refuses: a writer whose lease is gone (another node owns the
// session, or nobody does), or an op that does not follow the log's last.
enum class refusal { none, fenced, out_of_order };

// A session's links as the fleet has them: the tokens, and how many times
// one was regenerated (so that a node can tell newer tokens from older).
struct link_tokens {
  std::string editor, viewer;
  std::uint64_t version = 0;
};

// An entry of the inbox: an edit a participant on `node` made, or (`kind`
// "lock" or "unlock", `op` {"ids":[...]}) an edit lock it asked for.
struct inbox_entry {
  std::string id;  // the stream's
  std::string node, client, name;
  boost::json::object op;
  std::optional<std::uint32_t> re;
  std::string kind;  // empty: an edit
};

// An answer to one client on another node (an error for an edit it sent).
struct outbox_entry {
  std::string id;
  std::string client;
  std::string message;  // the whole message, as the client gets it
};

// A session's state in Redis and its log: every call is one round trip
// (a script where several keys must change together), on a connection of
// the caller's. The rules the scripts keep: only the lease's holder writes,
// op numbers follow each other without gaps, a snapshot and the log are read
// together. Errors are Redis's or the connection's.
class session_log {
 public:
  session_log(redis_connection& redis, std::string session);

  const std::string& session() const { return session_; }

  // Makes the session: its tokens, a snapshot at op 0, its name in the
  // fleet's set, and the session clock (ms since the epoch). False when it
  // existed already (then nothing changes).
  result<bool> create(const std::string& editor_token, const std::string& viewer_token,
                      const std::string& snapshot_text, std::int64_t clock_ms);
  // The session's state: meta, snapshot and every op after it; none when
  // there is no such session. `clock_ms` is the session clock's start.
  struct stored {
    level::stored_session session;
    std::int64_t clock_ms = 0;
  };
  result<std::optional<stored>> load();
  // Ops after op_seq (up to `count`), in order; a first op number other than
  // op_seq + 1 means the snapshot overtook the reader, who must load() again.
  result<std::vector<level::journal_record>> read_after(std::uint64_t op_seq, std::size_t count);

  // Takes the lease when nobody holds it, with a new epoch.
  result<std::optional<lease>> acquire(const std::string& node);
  // Keeps it another lease_ttl; false when it is no longer ours.
  result<bool> renew(const lease& held);
  // Lets it go (a clean stop), when it is ours.
  result<bool> release(const lease& held);
  // Who holds it, if anyone.
  result<std::optional<std::string>> holder();

  // Appends op `record.op_seq`; `inbox_id` (when the op came from the
  // inbox) becomes the cursor in the same step.
  result<refusal> append(const lease& held, const level::journal_record& record, const std::string& inbox_id);
  // The state as of op_seq (at most the log's last op), and the log before
  // it trimmed away.
  result<refusal> snapshot(const lease& held, std::uint64_t op_seq, const std::string& snapshot_text);
  // A new level as op `op_seq` (the log's next): its snapshot, and a
  // load_level record in the log that tells followers to read it.
  result<refusal> load_level(const lease& held, std::uint64_t op_seq, const std::string& snapshot_text,
                             const std::string& by);
  // A new link: the token of one role replaced, the other left as the fleet
  // has it, and the version counted up, in one step; the tokens after it.
  result<link_tokens> regenerate_token(bool editor, const std::string& token);
  // The tokens and their version.
  result<link_tokens> tokens();

  // An edit for the owner; returns its id.
  result<std::string> push_inbox(const inbox_entry& e);
  // The owner's answer to a client on `node` (an error); refusals are not in the log.
  result<bool> push_outbox(const std::string& node, const outbox_entry& e, const std::string& inbox_id);
  // The inbox cursor (where a new owner starts), "0-0" when none.
  result<std::string> cursor();
  // Inbox entries after entry `id` (up to `count`), in order; unreadable
  // entries are left out.
  result<std::vector<inbox_entry>> inbox_after(const std::string& id, std::size_t count);

 private:
  redis_connection& redis_;
  std::string session_;
  session_keys keys_;
};

std::string record_text(const level::journal_record& r);
// Stream entries of an XRANGE/XREAD reply: (id, field -> value).
struct stream_entry {
  std::string id;
  std::vector<std::pair<std::string, std::string>> fields;
  const std::string* field(const std::string& name) const;
};
// The journal record a log entry holds (its "r" field); errors name the entry.
result<level::journal_record> parse_record(const stream_entry& e);
std::vector<stream_entry> stream_entries(const redis_reply& reply);
result<inbox_entry> parse_inbox(const stream_entry& e);
// Whether stream entry id `a` ("<ms>-<seq>") comes after `b`.
bool stream_id_after(const std::string& a, const std::string& b);
outbox_entry parse_outbox(const stream_entry& e);
// Fleet-wide session names.
result<std::vector<std::string>> list_sessions(redis_connection& redis);

}  // namespace roomcast::fleet
