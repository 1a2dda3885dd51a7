#pragma once

#include <chrono>
#include <cstdint>
#include <filesystem>
#include <functional>
#include <map>
#include <memory>
#include <mutex>
#include <optional>
#include <string>
#include <vector>

#include <boost/asio/io_context.hpp>
#include <boost/asio/steady_timer.hpp>
#include <boost/asio/strand.hpp>
#include <boost/json/object.hpp>

#include "level/asset_store.hpp"
#include "level/edit_history.hpp"
#include "level/edit_ops.hpp"
#include "level/level.hpp"
#include "level/session_history.hpp"
#include "level/session_level.hpp"
#include "level/session_store.hpp"
#include "server/session/edit_locks.hpp"
#include "server/session/fleet_op_log.hpp"
#include "server/session/held_messages.hpp"
#include "server/session/journal_op_log.hpp"
#include "server/session/metrics.hpp"
#include "server/session/paced_timer.hpp"
#include "server/session/participants.hpp"
#include "server/session/protocol.hpp"
#include "server/session/scene_publisher.hpp"
#include "server/session/scene_snapshot.hpp"
#include "server/session/session_client.hpp"
#include "server/session/session_persistence.hpp"
#include "server/session/sprite_motion.hpp"
#include "server/session/tokens.hpp"

namespace roomcast::server {

// One shared session: the level, its current scene, the moving sprites, the
// participants and their edits (numbered, with an undo and a redo stack per
// participant). It owns the strand its state lives on and wires the parts
// that hold that state: the participants, the edit history, persistence and
// scene publication; every public function posts there and may be called
// from any thread. Lives as long as the server; participants are held weakly.
//
// level_session.cpp holds the coordination (joining, cameras, selections,
// links, timers), level_session_edits.cpp the edit pipeline, which commits
// through the op log (op_log.hpp: the local journal, or the fleet's log),
// level_session_files.cpp loading and saving level files and
// level_session_fleet.cpp what a fleet's owner and replicas do besides.
class level_session : public std::enable_shared_from_this<level_session> {
 public:
  using clock = std::chrono::steady_clock;

  using participant_info = server::participant_info;
  struct joined {
    std::string client_id;
    std::shared_ptr<const std::string> welcome;  // the whole welcome message
    std::shared_ptr<const scene_snapshot> scene;
    level::camera_doc camera;      // the spawn, or where a resumed participant was
    std::string refused;           // set instead of the rest when the session is full
    bool flying = false;           // the mode a resumed participant had
    std::uint64_t connection = 0;  // which connection of theirs this is, for leave
  };
  // What GET /api/sessions shows; safe to read from any thread.
  struct summary {
    std::string level;
    std::size_t participants = 0;
    // Who they are (the admin's session list shows them).
    struct person {
      std::string id, name;
      participant_role role = participant_role::viewer;
    };
    std::vector<person> people;
    bool fleet = false;  // in fleet mode
    bool owner = false;  // this node owns the session (fleet mode)
    // Every file the level names (models' assets and textures, sprites'
    // textures), relative to the levels root with '/', each once: what a
    // delete of an upload is checked against.
    std::vector<std::string> assets;
  };

  // `opened` is the level (open_session_level), whose warnings go to the
  // log. `assets` (which must outlive the session) loads what edits add;
  // asset paths are relative to its root. `level_file` is where save_level
  // writes by default (none for a bare OBJ: it needs a name).
  level_session(boost::asio::io_context& ioc, std::string name, level::session_level opened, metrics& stats,
                level::asset_store& assets, std::optional<std::filesystem::path> level_file = std::nullopt,
                token_pair tokens = token_pair{});
  ~level_session();

  const std::string& name() const { return name_; }
  // The level it opened with; read before start() only (then it is the strand's).
  const level::level_doc& initial_level() const { return level_; }
  // The level as its file holds it, when that is not the level it opened
  // with (a recovered session's edits are not saved yet); before start() only.
  void set_saved_level(level::level_doc saved) { saved_ = std::move(saved); }
  // Joins beyond this many participants are refused; set before start().
  void set_max_participants(std::size_t n) { participants_.set_max(n); }
  // How the session keeps its state on disk; set before start().
  struct persistence {
    std::unique_ptr<level::session_store> store;  // none: editing is off, for `failure`
    std::string failure;                          // why there is no store
    std::uint64_t op_seq = 0;                     // the op number the store's snapshot is at
    std::optional<level::id_counters> ids;        // a recovered session's (ids are never reused)
    std::size_t snapshot_every = 1000;            // ops between snapshots
    // A recovered session's history: the snapshot's level and the journal's
    // records replayed onto it (restore can go back as far as the snapshot).
    std::optional<level::level_doc> history_base;
    std::vector<level::journal_record> history_records;
  };
  // Every op's record then goes to the store's journal, and the op is
  // announced ("applied") once the disk holds it (group commit, on a thread
  // of the store's own); a snapshot replaces the journal now and then and at
  // stop(). Without this, edits live in memory only.
  void persist_to(persistence p);
  // Fleet mode (docs/scale-out.md): the session's state is in Redis, as of
  // op_seq when this is called (the server made or loaded it there), and
  // its op log is the journal of record. The node owns the session while it
  // holds the lease, applying edits from every node; otherwise it is a
  // render replica that follows the log and sends its clients' edits to the
  // owner. Set before start(), instead of persist_to().
  void join_fleet(fleet_settings settings, std::uint64_t op_seq, std::int64_t clock_ms);
  // Edits and loads that would take the level over this many triangles are
  // refused with too_large; set before start().
  void set_max_level_triangles(std::uint64_t n) { max_level_triangles_ = n; }
  // What the links in welcome and links messages start with: the server's
  // public URL ("https://levels.example.org"), or empty for links relative
  // to the page's own address; set before start().
  void set_link_base(std::string base) { link_base_ = std::move(base); }
  // The server's node id, named in welcome (none when empty); set before start().
  void set_node(std::string node) { node_ = std::move(node); }
  // The session's editor and viewer tokens; thread-safe.
  const session_tokens& tokens() const { return tokens_; }
  summary info() const;
  // Fleet mode: how many presence messages of other nodes this node has
  // read for the session (their avatars' moves); safe from any thread.
  std::uint64_t fleet_presence_messages() const;

  // Builds the scene again from the asset store (after an asset file was
  // replaced and the store forgot it), so that everyone sees the new file;
  // on the session's strand, thread-safe.
  void reload_assets();

  void start();  // sets the sprites walking
  void stop();   // stops the timers and disconnects everyone ("going away")

  // Adds a participant; `done` runs on the session's strand (post from there),
  // then everyone, the newcomer included, gets a presence message.
  void join(participant_info who, std::optional<std::uint32_t> re, std::function<void(joined)> done);
  // `connection` is the joined's: when the participant has resumed on another
  // connection since, they stay.
  void leave(std::string client_id, std::uint64_t connection);
  void update_camera(std::string client_id, level::camera_doc camera, bool flying);
  // Selects `ids` (none: nothing). An unknown id is answered with not_found
  // and changes nothing.
  void select(std::string client_id, std::vector<std::string> ids, std::optional<std::uint32_t> re);
  // An edit message (docs/protocol.md "Editing"), undo and redo included,
  // from an editor (the client session refuses a viewer's; a participant of
  // another node is an editor, or its node would not have sent it). An
  // accepted one is numbered and broadcast as "applied" to everyone, the
  // sender included; a refused one is answered to the sender alone.
  void edit(std::string client_id, boost::json::object op, std::optional<std::uint32_t> re);
  // An editor takes edit locks on `ids` (all or none; one someone else
  // holds is refused with `locked`), or releases them (none: all theirs).
  void lock(std::string client_id, std::vector<std::string> ids, std::optional<std::uint32_t> re);
  void unlock(std::string client_id, std::optional<std::vector<std::string>> ids);
  // How long a lock lasts without an edit or a renewal; set before start().
  void set_lock_idle(std::chrono::milliseconds idle) { locks_.set_idle(idle); }
  // An editor replaces the token of `role`: everyone else who joined with the
  // old one is told and disconnected; every editor gets the new links.
  void regenerate_link(std::string client_id, participant_role role, std::optional<std::uint32_t> re);
  // An editor removes participant `id` of this node: their connection ends
  // with end code "removed" and they cannot resume; the link still works
  // (regenerating it keeps them out). The asker gets {"type":"removed"}.
  void remove_participant(std::string client_id, std::string id, std::optional<std::uint32_t> re);
  // A page of the session's history (docs/protocol.md "History"): up to
  // `limit` entries older than op `before` (none: the newest), newest first,
  // answered to the asker alone; editors and viewers alike.
  void history(std::string client_id, std::optional<std::uint64_t> before, std::size_t limit,
               std::optional<std::uint32_t> re);

 private:
  void log_warnings(const std::vector<std::string>& warnings) const;
  void update_summary();
  void reply_error(const participant& p, error_kind kind, const std::string& message,
                   std::optional<std::uint32_t> re);
  bool has_object(const std::string& id) const;
  level::history_author author(const participant& p) const { return {p.id, p.name}; }
  std::string welcome(const participant& p, bool resumed, std::optional<std::uint32_t> re) const;
  boost::json::object links_json() const;
  void send_links(const std::string& asker, std::optional<std::uint32_t> re) const;
  // Closes the clients that joined with `role`'s old token (all but `keep`).
  void revoke_link(participant_role role, const std::string& keep);
  // Fleet mode: a new link, asked of this node (`asker`) or made on another.
  void fleet_regenerate_link(participant& p, participant_role role, std::optional<std::uint32_t> re);
  void adopt_tokens(const fleet::link_tokens& t, const std::string& asker, std::optional<std::uint32_t> re);
  void turn_editing_off(const std::string& read_only);

  // The edit pipeline (level_session_edits.cpp).
  void do_edit(participant& p, const boost::json::object& op, std::optional<std::uint32_t> re);
  void do_undo(participant& p, bool redo, std::optional<std::uint32_t> re);
  // `step`: what the op does to p's undo history (journal_record::step).
  std::optional<std::uint64_t> commit(participant& p, level::applied_edit& a, std::optional<std::uint32_t> re,
                                      const std::string& step);
  void commit_edit(participant& p, level::applied_edit& a, std::optional<std::uint32_t> re);
  // What commits an op whose scene is built: the owner's limits and op log,
  // or, for an op already in the log (a replica's), nothing to refuse.
  using commit_step = std::function<std::optional<op_refusal>(const render::scene& built)>;
  std::optional<op_refusal> apply_and_publish(level::applied_edit& a, const std::string& by,
                                              std::optional<std::uint32_t> re, const commit_step& commit);
  bool journal(const participant& p, const boost::json::object& op, std::optional<std::uint32_t> re);
  // p's request to the node that decides (a fleet replica's).
  void forward(const participant& p, boost::json::object request, std::optional<std::uint32_t> re,
               const std::string& kind);
  void broadcast_applied(const std::string& by, boost::json::object op, std::optional<std::uint32_t> re);
  void make_current(level::applied_edit& a, render::scene scene, const std::string& by,
                    std::optional<std::uint32_t> re);
  void dispatch_edit(participant& p, const boost::json::object& op, std::optional<std::uint32_t> re);
  // Announcing what the disk holds (level_session_edits.cpp).
  void on_flushed(std::uint64_t durable, const std::string& error);
  std::optional<std::string> lock_refusal(const participant& p, const level::applied_edit& a) const;
  std::uint64_t lock_hold(participant& p, const level::applied_edit& a);
  void schedule_lock_expiry();
  void take_lock(participant& p, const std::vector<std::string>& ids, std::optional<std::uint32_t> re);
  // Someone other than `by` holds one of `objects`: on this node or, for the
  // owner in fleet mode, on another.
  std::optional<std::string> held_by_other(const std::string& by,
                                           const std::vector<std::string>& objects) const;

  // The history and restore (level_session_history.cpp).
  void do_restore(participant& p, const boost::json::object& op, std::optional<std::uint32_t> re);
  // Op op_seq_, made by `by`, goes into the history.
  void note_op(const std::string& by, const boost::json::object& op);
  std::string name_of(const std::string& client_id) const;
  static std::int64_t now_ms();
  void seed_history(persistence& p);

  // Level files (level_session_files.cpp).
  void do_load_level(participant& p, const boost::json::object& op, std::optional<std::uint32_t> re);
  void do_save_level(participant& p, const boost::json::object& op, std::optional<std::uint32_t> re);
  std::optional<std::string> overwrite_refusal(const boost::json::object& op,
                                               const std::filesystem::path& file,
                                               const std::string& name) const;
  void replace_level(participant& p, const std::string& name, level::session_level next,
                     std::optional<std::filesystem::path> level_file, std::optional<std::uint32_t> re);

  // Fleet mode (level_session_fleet.cpp).
  void on_inbox(std::vector<fleet::inbox_entry> entries, bool backlog = false);
  void on_outbox(std::vector<fleet::outbox_entry> entries);
  void on_others_presence(const boost::json::array& others);
  void on_locks(const boost::json::object& table);
  std::string locks_json() const;
  void share_presence();
  void apply_logged(const level::journal_record& r);
  void resync(bool new_level, const std::string& by);
  void become_owner(fleet::lease held, std::uint64_t op_seq, const boost::json::object& locks);
  void lose_ownership(const std::string& why);

  // What clients see.
  void install_scene(render::scene scene, const level::level_doc& before);
  void publish_scene();
  void broadcast_presence();
  void schedule_presence();
  void schedule_avatars();
  void do_sprite_tick();

  boost::asio::strand<boost::asio::io_context::executor_type> strand_;
  std::string name_;
  level::level_doc level_;
  metrics& stats_;
  level::asset_store& assets_;
  std::optional<std::filesystem::path> level_file_;
  // The level as its file last held it (loaded or saved): the level has
  // unsaved changes while level_ differs from it.
  level::level_doc saved_;
  session_tokens tokens_;
  participants participants_;
  level::edit_history history_;
  // Every op with who and when, and what restore replays (op_history_ vs the
  // undo steps of history_).
  level::session_history op_history_;
  edit_locks locks_;
  session_persistence persistence_;
  // Where ops are committed: a journal_op_log on persistence_, or in fleet
  // mode a fleet_op_log, which fleet_ then points to.
  std::unique_ptr<op_log> log_;
  fleet_op_log* fleet_ = nullptr;
  scene_publisher scene_;
  std::vector<sprite_track> tracks_;
  mutable std::mutex summary_mutex_;
  summary summary_;
  std::uint64_t max_level_triangles_ = 16'000'000;
  std::string link_base_;
  std::string node_;
  bool stopped_ = false;
  bool started_ = false;

  std::uint64_t level_generation_ = 0;
  level::id_counters ids_;
  std::uint64_t op_seq_ = 0;

  boost::asio::steady_timer sprite_timer_;
  clock::time_point last_sprite_tick_;
  bool sprites_running_ = false;

  // Messages that wait for the disk; shared with the flusher's thread, which releases them.
  std::shared_ptr<held_messages> held_ = std::make_shared<held_messages>();

  boost::asio::steady_timer lock_timer_;
  bool lock_timer_armed_ = false;

  paced_timer presence_pace_;
  paced_timer avatar_pace_;

  // Fleet mode: the participants of other nodes, by client id: their undo
  // steps (every node keeps them, from the log) and, on the owner, their locks.
  struct remote_participant {
    participant who;
    std::string node;
    bool seen = false;  // in its node's presence: when it is not any more, its locks go
  };
  std::map<std::string, remote_participant> remote_;
  remote_participant& remote_of(const std::string& client, const std::string& name, const std::string& node);
  void follow_step(const level::journal_record& r, const level::applied_edit& a);
  std::string inbox_done_ = "0-0";    // the last inbox entry handled as the owner
  std::uint64_t tokens_version_ = 0;  // of the fleet's tokens this node has
};

}  // namespace roomcast::server
