#include "server/fleet/session_log.hpp"

#include <algorithm>
#include <charconv>

#include <boost/json.hpp>

#include "level/exact_json.hpp"

namespace roomcast::fleet {
namespace {

namespace json = boost::json;

// Each script checks before it writes, so that a refused call changes
// nothing. Their refusals are error replies starting with a code word.

// KEYS: meta snap seq sessions; ARGV: name editor viewer snapshot clock
constexpr const char* create_script = R"(
if redis.call('EXISTS', KEYS[1]) == 1 then return 0 end
redis.call('HSET', KEYS[1], 'name', ARGV[1], 'editor_token', ARGV[2], 'viewer_token', ARGV[3], 'clock', ARGV[5])
redis.call('SET', KEYS[2], ARGV[4])
redis.call('SET', KEYS[3], '0')
redis.call('SADD', KEYS[4], ARGV[1])
return 1
)";

// KEYS: meta snap log; ARGV: none. Reads the three in one step.
constexpr const char* load_script = R"(
if redis.call('EXISTS', KEYS[1]) == 0 then return false end
local snap = redis.call('GET', KEYS[2])
local seq = tonumber(string.match(snap, '"op_seq":(%d+)'))
return {redis.call('HGETALL', KEYS[1]), snap, redis.call('XRANGE', KEYS[3], (seq + 1) .. '-0', '+')}
)";

// KEYS: lease epoch; ARGV: node ttl
constexpr const char* acquire_script = R"(
if redis.call('EXISTS', KEYS[1]) == 1 then return false end
local epoch = redis.call('INCR', KEYS[2])
redis.call('SET', KEYS[1], ARGV[1] .. '/' .. epoch, 'PX', ARGV[2])
return epoch
)";

// KEYS: lease; ARGV: value ttl
constexpr const char* renew_script = R"(
if redis.call('GET', KEYS[1]) ~= ARGV[1] then return 0 end
redis.call('PEXPIRE', KEYS[1], ARGV[2])
return 1
)";

// KEYS: lease; ARGV: value
constexpr const char* release_script = R"(
if redis.call('GET', KEYS[1]) ~= ARGV[1] then return 0 end
redis.call('DEL', KEYS[1])
return 1
)";

// KEYS: lease seq log cursor; ARGV: value op_seq record inbox_id
constexpr const char* append_script = R"(
if redis.call('GET', KEYS[1]) ~= ARGV[1] then return redis.error_reply('FENCED the lease is not held') end
local last = tonumber(redis.call('GET', KEYS[2]) or '0')
if tonumber(ARGV[2]) ~= last + 1 then return redis.error_reply('ORDER the log is at op ' .. last) end
redis.call('XADD', KEYS[3], ARGV[2] .. '-0', 'r', ARGV[3])
redis.call('SET', KEYS[2], ARGV[2])
if ARGV[4] ~= '' then redis.call('SET', KEYS[4], ARGV[4]) end
return last + 1
)";

// KEYS: lease seq snap log; ARGV: value op_seq snapshot
constexpr const char* snapshot_script = R"(
if redis.call('GET', KEYS[1]) ~= ARGV[1] then return redis.error_reply('FENCED the lease is not held') end
local last = tonumber(redis.call('GET', KEYS[2]) or '0')
if tonumber(ARGV[2]) > last then return redis.error_reply('ORDER the log is at op ' .. last) end
redis.call('SET', KEYS[3], ARGV[3])
redis.call('XTRIM', KEYS[4], 'MINID', (tonumber(ARGV[2]) + 1) .. '-0')
return 1
)";

// KEYS: lease seq snap log; ARGV: value op_seq snapshot record
constexpr const char* load_level_script = R"(
if redis.call('GET', KEYS[1]) ~= ARGV[1] then return redis.error_reply('FENCED the lease is not held') end
local last = tonumber(redis.call('GET', KEYS[2]) or '0')
if tonumber(ARGV[2]) ~= last + 1 then return redis.error_reply('ORDER the log is at op ' .. last) end
redis.call('SET', KEYS[3], ARGV[3])
redis.call('XADD', KEYS[4], ARGV[2] .. '-0', 'r', ARGV[4])
redis.call('SET', KEYS[2], ARGV[2])
redis.call('XTRIM', KEYS[4], 'MINID', ARGV[2] .. '-0')
return 1
)";

// KEYS: outbox cursor; ARGV: client message inbox_id
constexpr const char* outbox_script = R"(
redis.call('XADD', KEYS[1], 'MAXLEN', '~', '1000', '*', 'client', ARGV[1], 'm', ARGV[2])
if ARGV[3] ~= '' then redis.call('SET', KEYS[2], ARGV[3]) end
return 1
)";

// KEYS: meta; ARGV: field token. Only the regenerated role's token is
// written, so that two editors regenerating the two links at once on two
// nodes both keep theirs.
constexpr const char* regenerate_script = R"(
if redis.call('EXISTS', KEYS[1]) == 0 then return redis.error_reply('GONE the session is not in the fleet') end
redis.call('HSET', KEYS[1], ARGV[1], ARGV[2])
local version = redis.call('HINCRBY', KEYS[1], 'links', 1)
local t = redis.call('HMGET', KEYS[1], 'editor_token', 'viewer_token')
return {t[1], t[2], version}
)";

// How long a node's outbox entries are kept: long enough for its follower.
constexpr int inbox_max = 100000;

std::vector<std::string> eval(const char* script, std::vector<std::string> keys,
                              std::vector<std::string> args) {
  std::vector<std::string> out{"EVAL", script, std::to_string(keys.size())};
  for (auto& k : keys) out.push_back(std::move(k));
  for (auto& a : args) out.push_back(std::move(a));
  return out;
}

// A script's refusal, or a reply that is not the kind expected.
result<refusal> refusal_of(const result<redis_reply>& r) {
  if (!r) return r.err();
  if (r->error_is("FENCED")) return refusal::fenced;
  if (r->error_is("ORDER")) return refusal::out_of_order;
  if (r->is_error()) return error{"redis: " + r->text};
  return refusal::none;
}

template <class T>
result<T> reply_error(const redis_reply& r) {
  return error{"redis: " + (r.is_error() ? r.text : std::string("an unexpected reply"))};
}

std::uint64_t to_count(std::string_view text) {
  std::uint64_t v = 0;
  std::from_chars(text.data(), text.data() + text.size(), v);
  return v;
}

}  // namespace

session_keys::session_keys(const std::string& session) {
  const std::string base = "rc:{" + session + "}:";
  meta = base + "meta";
  snap = base + "snap";
  seq = base + "seq";
  log = base + "log";
  lease = base + "lease";
  epoch = base + "epoch";
  inbox = base + "inbox";
  cursor = base + "cursor";
  presence = base + "presence";
  locks = base + "locks";
}

std::string session_keys::outbox(const std::string& node) const {
  return meta.substr(0, meta.size() - 4) + "out:" + node;
}

session_log::session_log(redis_connection& redis, std::string session)
    : redis_(redis), session_(std::move(session)), keys_(session_) {}

result<bool> session_log::create(const std::string& editor_token, const std::string& viewer_token,
                                 const std::string& snapshot_text, std::int64_t clock_ms) {
  auto r =
      redis_.command(eval(create_script, {keys_.meta, keys_.snap, keys_.seq, sessions_key},
                          {session_, editor_token, viewer_token, snapshot_text, std::to_string(clock_ms)}));
  if (!r) return r.err();
  if (r->type != redis_reply::kind::integer) return reply_error<bool>(*r);
  return r->integer == 1;
}

result<std::optional<session_log::stored>> session_log::load() {
  auto r = redis_.command(eval(load_script, {keys_.meta, keys_.snap, keys_.log}, {}));
  if (!r) return r.err();
  if (r->is_nil()) return std::optional<stored>();
  if (r->type != redis_reply::kind::array || r->items.size() != 3)
    return reply_error<std::optional<stored>>(*r);
  stored out;
  level::stored_session& s = out.session;
  const auto& meta = r->items[0].items;
  for (std::size_t i = 0; i + 1 < meta.size(); i += 2) {
    const std::string& k = meta[i].text;
    const std::string& v = meta[i + 1].text;
    if (k == "name") s.name = v;
    if (k == "editor_token") s.editor_token = v;
    if (k == "viewer_token") s.viewer_token = v;
    if (k == "clock") out.clock_ms = std::int64_t(to_count(v));
  }
  if (auto parsed = level::parse_snapshot_text(r->items[1].text, "the session's snapshot", s); !parsed)
    return parsed.err();
  for (const stream_entry& e : stream_entries(r->items[2])) {
    auto record = parse_record(e);
    if (!record) return record.err();
    if (record->op_seq != s.op_seq + s.records.size() + 1)
      return error{"log entry " + e.id + ": op " + std::to_string(record->op_seq) + " out of order"};
    s.records.push_back(std::move(*record));
  }
  return std::optional<stored>(std::move(out));
}

result<std::vector<level::journal_record>> session_log::read_after(std::uint64_t op_seq, std::size_t count) {
  auto r = redis_.command(
      {"XRANGE", keys_.log, std::to_string(op_seq + 1) + "-0", "+", "COUNT", std::to_string(count)});
  if (!r) return r.err();
  if (r->is_error()) return reply_error<std::vector<level::journal_record>>(*r);
  std::vector<level::journal_record> out;
  for (const stream_entry& e : stream_entries(*r)) {
    auto record = parse_record(e);
    if (!record) return record.err();
    out.push_back(std::move(*record));
  }
  return out;
}

result<std::optional<lease>> session_log::acquire(const std::string& node) {
  auto r = redis_.command(
      eval(acquire_script, {keys_.lease, keys_.epoch}, {node, std::to_string(lease_ttl.count())}));
  if (!r) return r.err();
  if (r->is_nil()) return std::optional<lease>();
  if (r->type != redis_reply::kind::integer) return reply_error<std::optional<lease>>(*r);
  return std::optional<lease>(lease{node, std::uint64_t(r->integer)});
}

result<bool> session_log::renew(const lease& held) {
  auto r =
      redis_.command(eval(renew_script, {keys_.lease}, {held.value(), std::to_string(lease_ttl.count())}));
  if (!r) return r.err();
  if (r->type != redis_reply::kind::integer) return reply_error<bool>(*r);
  return r->integer == 1;
}

result<bool> session_log::release(const lease& held) {
  auto r = redis_.command(eval(release_script, {keys_.lease}, {held.value()}));
  if (!r) return r.err();
  if (r->type != redis_reply::kind::integer) return reply_error<bool>(*r);
  return r->integer == 1;
}

result<std::optional<std::string>> session_log::holder() {
  auto r = redis_.command({"GET", keys_.lease});
  if (!r) return r.err();
  if (r->is_nil()) return std::optional<std::string>();
  if (r->type != redis_reply::kind::string) return reply_error<std::optional<std::string>>(*r);
  return std::optional<std::string>(r->text);
}

result<refusal> session_log::append(const lease& held, const level::journal_record& record,
                                    const std::string& inbox_id) {
  return refusal_of(
      redis_.command(eval(append_script, {keys_.lease, keys_.seq, keys_.log, keys_.cursor},
                          {held.value(), std::to_string(record.op_seq), record_text(record), inbox_id})));
}

result<refusal> session_log::snapshot(const lease& held, std::uint64_t op_seq,
                                      const std::string& snapshot_text) {
  return refusal_of(redis_.command(eval(snapshot_script, {keys_.lease, keys_.seq, keys_.snap, keys_.log},
                                        {held.value(), std::to_string(op_seq), snapshot_text})));
}

result<refusal> session_log::load_level(const lease& held, std::uint64_t op_seq,
                                        const std::string& snapshot_text, const std::string& by) {
  level::journal_record marker;
  marker.op_seq = op_seq;
  marker.by = by;
  marker.op = json::object{{"op", "load_level"}};
  return refusal_of(
      redis_.command(eval(load_level_script, {keys_.lease, keys_.seq, keys_.snap, keys_.log},
                          {held.value(), std::to_string(op_seq), snapshot_text, record_text(marker)})));
}

namespace {

// {editor, viewer, version}: the reply of regenerate_script and of tokens().
result<link_tokens> link_tokens_of(const redis_reply& r) {
  if (r.type != redis_reply::kind::array || r.items.size() != 3 || r.items[0].is_nil() || r.items[1].is_nil())
    return reply_error<link_tokens>(r);
  const redis_reply& v = r.items[2];
  return link_tokens{r.items[0].text, r.items[1].text,
                     v.type == redis_reply::kind::integer ? std::uint64_t(v.integer) : to_count(v.text)};
}

}  // namespace

result<link_tokens> session_log::regenerate_token(bool editor, const std::string& token) {
  auto r = redis_.command(
      eval(regenerate_script, {keys_.meta}, {editor ? "editor_token" : "viewer_token", token}));
  if (!r) return r.err();
  return link_tokens_of(*r);
}

result<link_tokens> session_log::tokens() {
  auto r = redis_.command({"HMGET", keys_.meta, "editor_token", "viewer_token", "links"});
  if (!r) return r.err();
  return link_tokens_of(*r);
}

result<std::string> session_log::push_inbox(const inbox_entry& e) {
  std::vector<std::string> args{
      "XADD",   keys_.inbox, "MAXLEN", "~",  std::to_string(inbox_max), "*", "node", e.node, "client",
      e.client, "name",      e.name,   "op", json::serialize(e.op)};
  if (e.re) {
    args.push_back("re");
    args.push_back(std::to_string(*e.re));
  }
  if (!e.kind.empty()) {
    args.push_back("kind");
    args.push_back(e.kind);
  }
  auto r = redis_.command(args);
  if (!r) return r.err();
  if (r->type != redis_reply::kind::string) return reply_error<std::string>(*r);
  return r->text;
}

result<bool> session_log::push_outbox(const std::string& node, const outbox_entry& e,
                                      const std::string& inbox_id) {
  auto r = redis_.command(
      eval(outbox_script, {keys_.outbox(node), keys_.cursor}, {e.client, e.message, inbox_id}));
  if (!r) return r.err();
  if (r->is_error()) return reply_error<bool>(*r);
  return true;
}

result<std::string> session_log::cursor() {
  auto r = redis_.command({"GET", keys_.cursor});
  if (!r) return r.err();
  if (r->is_nil()) return std::string("0-0");
  if (r->type != redis_reply::kind::string) return reply_error<std::string>(*r);
  return r->text;
}

result<std::vector<inbox_entry>> session_log::inbox_after(const std::string& id, std::size_t count) {
  auto r = redis_.command({"XRANGE", keys_.inbox, "(" + id, "+", "COUNT", std::to_string(count)});
  if (!r) return r.err();
  if (r->is_error()) return reply_error<std::vector<inbox_entry>>(*r);
  std::vector<inbox_entry> out;
  for (const stream_entry& e : stream_entries(*r))
    if (auto parsed = parse_inbox(e)) out.push_back(std::move(*parsed));
  return out;
}

result<level::journal_record> parse_record(const stream_entry& e) {
  const std::string* text = e.field("r");
  if (!text) return error{"log entry " + e.id + ": no record"};
  auto record = level::parse_journal_line(*text);
  if (!record) return error{"log entry " + e.id + ": " + record.message()};
  return record;
}

std::string record_text(const level::journal_record& r) {
  std::string line = level::journal_line(r);
  line.pop_back();  // the newline
  return line;
}

const std::string* stream_entry::field(const std::string& name) const {
  for (const auto& [k, v] : fields)
    if (k == name) return &v;
  return nullptr;
}

std::vector<stream_entry> stream_entries(const redis_reply& reply) {
  std::vector<stream_entry> out;
  for (const redis_reply& item : reply.items) {
    if (item.items.size() != 2) continue;
    stream_entry e;
    e.id = item.items[0].text;
    const auto& f = item.items[1].items;
    for (std::size_t i = 0; i + 1 < f.size(); i += 2) e.fields.emplace_back(f[i].text, f[i + 1].text);
    out.push_back(std::move(e));
  }
  return out;
}

result<inbox_entry> parse_inbox(const stream_entry& e) {
  inbox_entry out;
  out.id = e.id;
  const std::string *node = e.field("node"), *client = e.field("client"), *name = e.field("name"),
                    *op = e.field("op");
  if (!node || !client || !name || !op) return error{"inbox entry " + e.id + ": a field is missing"};
  out.node = *node;
  out.client = *client;
  out.name = *name;
  auto value = level::parse_json_exact(*op);
  if (!value || !value->is_object()) return error{"inbox entry " + e.id + ": the op is not a JSON object"};
  out.op = std::move(value->as_object());
  if (const std::string* re = e.field("re")) out.re = std::uint32_t(to_count(*re));
  if (const std::string* kind = e.field("kind")) out.kind = *kind;
  return out;
}

bool stream_id_after(const std::string& a, const std::string& b) {
  const auto parts = [](const std::string& id) {
    const auto dash = id.find('-');
    return std::pair(to_count(id.substr(0, dash)),
                     dash == std::string::npos ? 0 : to_count(id.substr(dash + 1)));
  };
  return parts(a) > parts(b);
}

outbox_entry parse_outbox(const stream_entry& e) {
  outbox_entry out;
  out.id = e.id;
  if (const std::string* c = e.field("client")) out.client = *c;
  if (const std::string* m = e.field("m")) out.message = *m;
  return out;
}

result<std::vector<std::string>> list_sessions(redis_connection& redis) {
  auto r = redis.command({"SMEMBERS", sessions_key});
  if (!r) return r.err();
  if (r->type != redis_reply::kind::array) return reply_error<std::vector<std::string>>(*r);
  std::vector<std::string> out;
  for (const redis_reply& item : r->items) out.push_back(item.text);
  std::sort(out.begin(), out.end());
  return out;
}

}  // namespace roomcast::fleet
