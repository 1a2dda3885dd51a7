#include "tests/session/crash_states.hpp"

#include <sys/stat.h>

#include <fstream>
#include <set>
#include <sstream>

namespace roomcast::test {

namespace fs = std::filesystem;
using common::file_event;

void crash_model::add_existing(const fs::path& file) {
  std::ifstream in(file, std::ios::binary);
  std::stringstream s;
  s << in.rdbuf();
  struct stat st {};
  ::stat(file.c_str(), &st);
  nodes_.push_back({s.str(), {}});
  const int node = int(nodes_.size() - 1);
  by_inode_[std::uint64_t(st.st_ino)] = node;
  folder& f = folders_[file.parent_path().string()];
  f.durable[file.filename().string()] = node;
  f.current[file.filename().string()] = node;
}

void crash_model::apply(const file_event& e) {
  switch (e.what) {
    case file_event::kind::create: {
      nodes_.push_back({});
      const int node = int(nodes_.size() - 1);
      by_inode_[e.inode] = node;  // an inode number freed and used again is a new file
      const fs::path p(e.path);
      folder& f = folders_[p.parent_path().string()];
      f.current[p.filename().string()] = node;
      f.pending.push_back({{}, p.filename().string(), node});
      return;
    }
    case file_event::kind::write:
    case file_event::kind::truncate:
      if (auto it = by_inode_.find(e.inode); it != by_inode_.end())
        nodes_[std::size_t(it->second)].pending.push_back(
            {e.what == file_event::kind::truncate, e.offset, e.bytes});
      return;
    case file_event::kind::sync:
      if (auto it = by_inode_.find(e.inode); it != by_inode_.end()) {
        file_node& n = nodes_[std::size_t(it->second)];
        for (const file_op& op : n.pending) apply_op(n.durable, op, SIZE_MAX);
        n.pending.clear();
      }
      return;
    case file_event::kind::rename: {
      const fs::path from(e.path), to(e.to);
      folder& f = folders_[from.parent_path().string()];
      const auto it = f.current.find(from.filename().string());
      if (it == f.current.end()) return;
      const int node = it->second;
      f.current.erase(it);
      f.current[to.filename().string()] = node;
      f.pending.push_back({from.filename().string(), to.filename().string(), node});
      return;
    }
    case file_event::kind::sync_folder: {
      folder& f = folders_[e.path];
      f.durable = f.current;
      f.pending.clear();
      return;
    }
  }
}

void crash_model::apply_op(std::string& content, const file_op& op, std::size_t cut) {
  if (op.truncate) {
    content.resize(op.offset);
    return;
  }
  const std::string bytes = op.bytes.substr(0, std::min(cut, op.bytes.size()));
  if (content.size() < op.offset) content.resize(op.offset, '\0');
  content.replace(op.offset, std::min(bytes.size(), content.size() - op.offset), bytes);
  if (content.size() < op.offset + bytes.size()) content.append(bytes.substr(content.size() - op.offset));
}

// A file's: none of its changes, each prefix, and each prefix whose last
// write is cut to 1 byte or to half of it. A folder's: each prefix.
std::vector<crash_model::keep> crash_model::options(const unit& u) const {
  std::vector<keep> out;
  for (std::size_t n = 0; n <= u.count; ++n) {
    out.push_back({n, SIZE_MAX});
    if (!u.is_file || n == 0) continue;
    const file_op& last = nodes_[std::size_t(u.node)].pending[n - 1];
    if (last.truncate || last.bytes.size() < 2) continue;
    out.push_back({n, 1});
    out.push_back({n, last.bytes.size() / 2});
  }
  return out;
}

crash_model::disk crash_model::build(const std::vector<unit>& units, const std::vector<keep>& kept) const {
  std::map<int, keep> file_keep;
  std::map<std::string, std::size_t> folder_keep;
  for (std::size_t i = 0; i < units.size(); ++i) {
    if (units[i].is_file)
      file_keep[units[i].node] = kept[i];
    else
      folder_keep[units[i].folder] = kept[i].ops;
  }
  disk out;
  for (const auto& [path, f] : folders_) {
    std::map<std::string, int> entries = f.durable;
    const std::size_t n = folder_keep.count(path) ? folder_keep.at(path) : 0;
    for (std::size_t i = 0; i < n && i < f.pending.size(); ++i) {
      if (!f.pending[i].from.empty()) entries.erase(f.pending[i].from);
      entries[f.pending[i].to] = f.pending[i].node;
    }
    for (const auto& [name, node] : entries) {
      const file_node& fn = nodes_[std::size_t(node)];
      std::string content = fn.durable;
      const auto k = file_keep.find(node);
      const std::size_t ops = k == file_keep.end() ? 0 : k->second.ops;
      for (std::size_t i = 0; i < ops; ++i)
        apply_op(content, fn.pending[i], i + 1 == ops ? k->second.last_cut : SIZE_MAX);
      out[(fs::path(path) / name).string()] = std::move(content);
    }
  }
  return out;
}

std::vector<crash_model::disk> crash_model::states(std::size_t random_states, std::mt19937& rng) const {
  std::vector<unit> units;
  for (std::size_t i = 0; i < nodes_.size(); ++i)
    if (!nodes_[i].pending.empty()) units.push_back({true, int(i), {}, nodes_[i].pending.size()});
  for (const auto& [path, f] : folders_)
    if (!f.pending.empty()) units.push_back({false, -1, path, f.pending.size()});
  std::vector<std::vector<keep>> opts;
  for (const unit& u : units) opts.push_back(options(u));

  std::vector<std::vector<keep>> picks;
  std::vector<keep> none, all;
  for (const auto& o : opts) {
    none.push_back(o.front());
    all.push_back(o.back().last_cut == SIZE_MAX ? o.back() : keep{o.back().ops, SIZE_MAX});
  }
  picks.push_back(none);
  picks.push_back(all);
  for (std::size_t i = 0; i < units.size(); ++i)
    for (const keep& k : opts[i])
      for (const auto* base : {&none, &all}) {
        auto p = *base;
        p[i] = k;
        picks.push_back(std::move(p));
      }
  for (std::size_t r = 0; r < random_states && !units.empty(); ++r) {
    std::vector<keep> p;
    for (const auto& o : opts)
      p.push_back(o[std::uniform_int_distribution<std::size_t>(0, o.size() - 1)(rng)]);
    picks.push_back(std::move(p));
  }
  std::vector<disk> out;
  std::set<disk> seen;
  for (const auto& p : picks)
    if (auto d = build(units, p); seen.insert(d).second) out.push_back(std::move(d));
  return out;
}

}  // namespace roomcast::test
