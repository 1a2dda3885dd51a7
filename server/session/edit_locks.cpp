#include "server/session/edit_locks.hpp"

#include <algorithm>

namespace roomcast::server {
namespace {

held_lock* find_lock(participant& p, const std::string& object) {
  const auto it =
      std::find_if(p.locks.begin(), p.locks.end(), [&](const held_lock& l) { return l.object == object; });
  return it == p.locks.end() ? nullptr : &*it;
}

bool holds(const participant& p, const std::string& object) {
  return std::any_of(p.locks.begin(), p.locks.end(), [&](const held_lock& l) { return l.object == object; });
}

}  // namespace

std::optional<std::string> edit_locks::refusal(const std::vector<participant>& list, const std::string& by,
                                               const std::vector<std::string>& objects) {
  for (const std::string& object : objects)
    for (const participant& p : list)
      if (p.id != by && holds(p, object)) return object + " is being edited by " + p.name;
  return std::nullopt;
}

std::optional<std::string> edit_locks::refusal(const participant& holder, const std::string& by,
                                               const std::vector<std::string>& objects) {
  if (holder.id == by) return std::nullopt;
  for (const std::string& object : objects)
    if (holds(holder, object)) return object + " is being edited by " + holder.name;
  return std::nullopt;
}

void edit_locks::lock(participant& p, const std::vector<std::string>& objects) {
  const auto now = now_();
  const std::uint64_t hold = next_hold_++;
  for (const std::string& object : objects) {
    if (held_lock* l = find_lock(p, object))
      l->last = now;
    else
      p.locks.push_back(held_lock{object, hold, now});
  }
}

bool edit_locks::unlock(participant& p, const std::vector<std::string>* objects) {
  const std::size_t before = p.locks.size();
  if (!objects) {
    p.locks.clear();
  } else {
    std::erase_if(p.locks, [&](const held_lock& l) {
      return std::find(objects->begin(), objects->end(), l.object) != objects->end();
    });
  }
  return p.locks.size() != before;
}

std::uint64_t edit_locks::edited(participant& p, const std::vector<std::string>& objects) {
  const auto now = now_();
  std::optional<std::uint64_t> hold;
  bool one_hold = !objects.empty();
  for (const std::string& object : objects) {
    held_lock* l = find_lock(p, object);
    if (!l) {
      one_hold = false;
      continue;
    }
    l->last = now;
    if (hold && *hold != l->hold) one_hold = false;
    hold = l->hold;
  }
  return one_hold ? *hold : 0;
}

bool edit_locks::release(std::vector<participant>& list, const std::string& object) {
  bool any = false;
  for (participant& p : list)
    any = std::erase_if(p.locks, [&](const held_lock& l) { return l.object == object; }) || any;
  return any;
}

bool edit_locks::expire(std::vector<participant>& list) {
  bool any = false;
  for (participant& p : list) any = expire(p) || any;
  return any;
}

bool edit_locks::expire(participant& p) {
  const auto now = now_();
  return std::erase_if(p.locks, [&](const held_lock& l) { return now - l.last >= idle_; }) > 0;
}

std::optional<edit_locks::clock::time_point> edit_locks::next_expiry(
    const std::vector<participant>& list) const {
  std::optional<clock::time_point> first;
  for (const participant& p : list)
    if (auto t = next_expiry(p); t && (!first || *t < *first)) first = t;
  return first;
}

std::optional<edit_locks::clock::time_point> edit_locks::next_expiry(const participant& p) const {
  std::optional<clock::time_point> first;
  for (const held_lock& l : p.locks)
    if (!first || l.last + idle_ < *first) first = l.last + idle_;
  return first;
}

}  // namespace roomcast::server
