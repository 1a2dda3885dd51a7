#pragma once

#include <chrono>
#include <cstdint>
#include <functional>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include <boost/json/array.hpp>

#include "level/edit_history.hpp"
#include "level/level.hpp"
#include "server/session/held_lock.hpp"
#include "server/session/session_client.hpp"
#include "server/session/tokens.hpp"

namespace roomcast::server {

// Who asks to join a session.
struct participant_info {
  std::string name;
  participant_role role = participant_role::viewer;
  std::weak_ptr<session_client> client;
  std::string resume;  // a resume token from an earlier welcome, or empty
};

// A participant of a session: who they are, where they look, what they
// selected and can undo, and their connection.
struct participant {
  std::string id, name, color;
  participant_role role = participant_role::viewer;
  level::camera_doc camera;
  bool flying = false;  // walking, the default, or flying (docs/protocol.md "Walking and flying")
  std::optional<std::string> selection;    // the first selected object, or none
  std::vector<std::string> also_selected;  // the rest of a multi-selection, in order
  std::weak_ptr<session_client> client;
  level::undo_stacks steps;
  std::string resume_token;
  std::optional<std::uint32_t> last_edit_seq;  // the highest edit seq handled
  std::vector<held_lock> locks;                // the objects they hold (edit_locks), while connected
};

// Everything p has selected, `selection` first.
std::vector<std::string> selected(const participant& p);
// Selects `ids` (none: nothing), the first as `selection`.
void set_selection(participant& p, std::vector<std::string> ids);

// The one loop over live connections: f(participant, client) for each
// participant of `list` whose connection is still there.
template <class F>
void for_each_client(const std::vector<participant>& list, F&& f) {
  for (const participant& p : list)
    if (auto c = p.client.lock()) f(p, *c);
}

// A session's participants, and those whose connection dropped a short while
// ago and may still resume (keeping their id, name, colour, camera,
// selection and steps to undo). No clock of its own: time comes from the
// function it is given. Used on the session's strand only.
class participants {
 public:
  using clock = std::chrono::steady_clock;
  using now_function = std::function<clock::time_point()>;
  // How long one whose connection dropped may resume, and how many such are kept.
  static constexpr auto resume_window = std::chrono::seconds(60);
  static constexpr std::size_t max_away = 256;

  explicit participants(now_function now = clock::now) : now_(std::move(now)) {}

  // Ids are "<prefix>c1", "<prefix>c2"...: a fleet's nodes each have their own prefix.
  void set_id_prefix(std::string prefix) { id_prefix_ = std::move(prefix); }
  // Joins beyond this many are refused.
  void set_max(std::size_t n) { max_ = n; }
  std::size_t max() const { return max_; }

  struct arrival {
    participant* who = nullptr;  // none: the session is full
    bool resumed = false;
  };
  // Adds `who`: the participant their resume token names, or a new one at
  // `spawn` with the next id and a colour nobody present wears. The role is
  // the one shown now (a resumed editor back with the viewer link has nothing
  // to undo); a selection of an object that `exists` no longer is dropped.
  arrival join(participant_info who, const level::camera_doc& spawn,
               const std::function<bool(const std::string&)>& exists);
  // Keeps the participant a while to resume (their locks released at once);
  // false for an unknown id.
  bool leave(const std::string& id);
  // Removes everyone of `role` but `keep`, and nobody of it may resume (their
  // link is dead); returns those removed, to be told.
  std::vector<participant> drop_role(participant_role role, const std::string& keep);
  // Removes `id` for good (not kept to resume); none for an unknown id.
  std::optional<participant> remove(const std::string& id);

  // Nobody has `id` selected any more (it was removed); false when nobody had.
  bool deselect(const std::string& id);
  // A new level: nothing to undo, selected or locked, everyone at its spawn.
  void start_afresh(const level::camera_doc& spawn);

  // Fleet mode: the participants of other nodes, as their nodes list them
  // (presence entries), shown in presence and drawn, never sent to.
  void set_guests(const boost::json::array& entries);
  const std::vector<participant>& guests() const { return guests_; }
  // This node's own participants' entries (what other nodes show).
  boost::json::array own_json() const;

  participant* find(const std::string& id);
  std::vector<participant>& list() { return present_; }
  const std::vector<participant>& list() const { return present_; }
  std::size_t size() const { return present_.size(); }

  // Calls f(participant, client) on everyone whose connection is still there.
  template <class F>
  void for_each_client(F&& f) const {
    server::for_each_client(present_, f);
  }
  // `text` to everyone, or to the editors only.
  void send_all(const std::shared_ptr<const std::string>& text, bool replaceable) const;
  void send_editors(const std::shared_ptr<const std::string>& text) const;

  // [{"id","name","role","color","camera","mode","selection","selections","locks"}], as presence and
  // welcome list them.
  boost::json::array to_json() const;
  std::string presence_message() const;

 private:
  struct away {
    participant who;
    clock::time_point until;
  };

  std::optional<participant> resume(const std::string& token);
  participant newcomer(const level::camera_doc& spawn);
  std::string pick_color() const;

  now_function now_;
  std::size_t max_ = 64;
  std::vector<participant> present_;
  std::vector<away> away_;
  std::vector<participant> guests_;
  boost::json::array guest_entries_;
  std::uint64_t next_id_ = 1;
  std::string id_prefix_;
};

}  // namespace roomcast::server
