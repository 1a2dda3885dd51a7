#include "server/session/participants.hpp"

#include <algorithm>
#include <array>

#include <boost/json/serialize.hpp>

#include "server/session/messages.hpp"

namespace roomcast::server {
namespace {

namespace json = boost::json;

// Distinct colours for participants' markers, in the order they are handed out.
constexpr std::array<const char*, 12> palette{"#e6194b", "#3cb44b", "#4363d8", "#f58231",
                                              "#911eb4", "#46f0f0", "#f032e6", "#bcf60c",
                                              "#ffe119", "#008080", "#e6beff", "#9a6324"};

}  // namespace

std::vector<std::string> selected(const participant& p) {
  std::vector<std::string> all;
  if (p.selection) all.push_back(*p.selection);
  all.insert(all.end(), p.also_selected.begin(), p.also_selected.end());
  return all;
}

void set_selection(participant& p, std::vector<std::string> ids) {
  p.selection.reset();
  if (!ids.empty()) p.selection = std::move(ids.front());
  p.also_selected.assign(std::make_move_iterator(ids.begin() + (ids.empty() ? 0 : 1)),
                         std::make_move_iterator(ids.end()));
}

participants::arrival participants::join(participant_info who, const level::camera_doc& spawn,
                                         const std::function<bool(const std::string&)>& exists) {
  const auto now = now_();
  away_.erase(std::remove_if(away_.begin(), away_.end(), [&](const away& a) { return a.until <= now; }),
              away_.end());
  std::shared_ptr<session_client> replaced;
  std::optional<participant> back = who.resume.empty() ? std::nullopt : resume(who.resume, replaced);
  const bool resumed = back.has_value();
  // (One taken over from their old connection left a place as they took it.)
  if (present_.size() >= max_) {
    if (back) away_.push_back({std::move(*back), now + resume_window});
    return {};
  }
  participant p = resumed ? std::move(*back) : newcomer(spawn);
  p.connection = next_connection_++;
  if (!who.name.empty() || !resumed)
    p.name = who.name.empty() ? "Guest " + p.id.substr(1) : std::move(who.name);
  p.role = who.role;
  if (p.role == participant_role::viewer) p.steps.clear();
  std::vector<std::string> still = selected(p);
  std::erase_if(still, [&](const std::string& id) { return !exists(id); });
  set_selection(p, std::move(still));
  p.client = std::move(who.client);
  present_.push_back(std::move(p));
  return {&present_.back(), resumed, std::move(replaced)};
}

// The participant kept under `token`, taken out of those away; or taken from
// their connection, which is put in `replaced`, when they are still present:
// a page whose link dropped may come back before the server sees the drop.
std::optional<participant> participants::resume(const std::string& token,
                                                std::shared_ptr<session_client>& replaced) {
  for (auto it = away_.begin(); it != away_.end(); ++it)
    if (tokens_equal(it->who.resume_token, token)) {
      participant p = std::move(it->who);
      away_.erase(it);
      return p;
    }
  for (auto it = present_.begin(); it != present_.end(); ++it)
    if (tokens_equal(it->resume_token, token)) {
      replaced = it->client.lock();
      participant p = std::move(*it);
      present_.erase(it);
      return p;
    }
  return std::nullopt;
}

participant participants::newcomer(const level::camera_doc& spawn) {
  participant p;
  p.id = id_prefix_ + "c" + std::to_string(next_id_++);
  p.color = pick_color();
  p.camera = spawn;
  p.resume_token = random_token();
  return p;
}

std::string participants::pick_color() const {
  for (const char* c : palette)
    if (std::none_of(present_.begin(), present_.end(), [&](const participant& p) { return p.color == c; }))
      return c;
  return palette[present_.size() % palette.size()];
}

bool participants::leave(const std::string& id, std::uint64_t connection) {
  const auto it =
      std::find_if(present_.begin(), present_.end(), [&](const participant& p) { return p.id == id; });
  if (it == present_.end() || it->connection != connection) return false;
  it->locks.clear();  // nobody waits a resume window for an object
  away_.push_back({std::move(*it), now_() + resume_window});
  if (away_.size() > max_away) away_.erase(away_.begin());
  present_.erase(it);
  return true;
}

std::vector<participant> participants::drop_role(participant_role role, const std::string& keep) {
  std::vector<participant> dropped;
  for (auto it = present_.begin(); it != present_.end();) {
    if (it->role == role && it->id != keep) {
      dropped.push_back(std::move(*it));
      it = present_.erase(it);
    } else {
      ++it;
    }
  }
  away_.erase(std::remove_if(away_.begin(), away_.end(), [&](const away& a) { return a.who.role == role; }),
              away_.end());
  return dropped;
}

std::optional<participant> participants::remove(const std::string& id) {
  const auto it =
      std::find_if(present_.begin(), present_.end(), [&](const participant& p) { return p.id == id; });
  if (it == present_.end()) return std::nullopt;
  participant gone = std::move(*it);
  present_.erase(it);
  return gone;
}

bool participants::deselect(const std::string& id) {
  bool changed = false;
  for (participant& p : present_) {
    std::vector<std::string> ids = selected(p);
    if (std::erase(ids, id) == 0) continue;
    set_selection(p, std::move(ids));
    changed = true;
  }
  return changed;
}

void participants::start_afresh(const level::camera_doc& spawn) {
  for (participant& p : present_) {
    p.steps.clear();
    set_selection(p, {});
    p.locks.clear();
    p.camera = spawn;
  }
}

participant* participants::find(const std::string& id) {
  for (participant& p : present_)
    if (p.id == id) return &p;
  return nullptr;
}

void participants::send_all(const std::shared_ptr<const std::string>& text, bool replaceable) const {
  for_each_client([&](const participant&, session_client& c) { c.deliver_text(text, replaceable); });
}

void participants::send_editors(const std::shared_ptr<const std::string>& text) const {
  for_each_client([&](const participant& p, session_client& c) {
    if (p.role == participant_role::editor) c.deliver_text(text, false);
  });
}

json::array participants::to_json() const {
  json::array list = own_json();
  for (const json::value& g : guest_entries_) list.push_back(g);
  return list;
}

namespace {

double number_or(const json::value* v, double fallback) {
  return v && v->is_number() ? v->to_number<double>() : fallback;
}

std::string string_or_empty(const json::object& o, std::string_view key) {
  const json::value* v = o.if_contains(key);
  return v && v->is_string() ? std::string(v->get_string()) : std::string();
}

}  // namespace

void participants::set_guests(const json::array& entries) {
  guests_.clear();
  guest_entries_.clear();
  for (const json::value& v : entries) {
    if (!v.is_object()) continue;
    const json::object& e = v.as_object();
    participant g;
    g.id = string_or_empty(e, "id");
    if (g.id.empty() || find(g.id)) continue;
    g.name = string_or_empty(e, "name");
    g.color = string_or_empty(e, "color");
    if (const json::value* c = e.if_contains("camera"); c && c->is_object()) {
      const json::object& cam = c->as_object();
      if (const json::value* pos = cam.if_contains("position");
          pos && pos->is_array() && pos->as_array().size() == 3)
        for (std::size_t i = 0; i < 3; ++i) g.camera.position[i] = number_or(&pos->as_array()[i], 0);
      g.camera.yaw = number_or(cam.if_contains("yaw"), 0);
      g.camera.pitch = number_or(cam.if_contains("pitch"), 0);
    }
    std::vector<std::string> ids;
    if (const json::value* sel = e.if_contains("selections"); sel && sel->is_array())
      for (const json::value& id : sel->as_array())
        if (id.is_string()) ids.emplace_back(id.get_string());
    set_selection(g, std::move(ids));
    guests_.push_back(std::move(g));
    guest_entries_.push_back(v);
  }
}

json::array participants::own_json() const {
  json::array list;
  for (const participant& p : present_) {
    json::object e;
    e["id"] = p.id;
    e["name"] = p.name;
    e["role"] = to_string(p.role);
    e["color"] = p.color;
    e["camera"] = camera_to_json(p.camera);
    e["mode"] = p.flying ? "fly" : "walk";
    if (p.selection)
      e["selection"] = *p.selection;
    else
      e["selection"] = nullptr;
    json::array& all = e["selections"].emplace_array();
    for (const std::string& id : selected(p)) all.push_back(json::value(id));
    json::array& locks = e["locks"].emplace_array();
    for (const held_lock& l : p.locks) locks.push_back(json::value(l.object));
    list.push_back(std::move(e));
  }
  return list;
}

std::string participants::presence_message() const {
  json::object out;
  out["type"] = "presence";
  out["participants"] = to_json();
  return json::serialize(out);
}

}  // namespace roomcast::server
