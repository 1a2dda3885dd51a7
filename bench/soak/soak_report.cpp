#include "bench/soak/soak_report.hpp"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <fstream>
#include <map>
#include <optional>
#include <thread>
#include <vector>

#include <boost/json.hpp>

#include "bench/support/bench_support.hpp"

namespace roomcast::bench::soak {

namespace json = boost::json;

namespace {

using counts = std::map<std::string, std::uint64_t>;

// ---------------------------------------------------------------------------------
// Figures as text and as JSON.

std::string mib(long long kib) {
  return kib < 0 ? std::string("-") : fmt("%.1f", double(kib) / 1024.0);
}

std::string codes(const counts& m) {
  std::string out;
  for (const auto& [code, n] : m)
    out += (out.empty() ? "" : " ") + (code.empty() ? "?" : code) + "=" + std::to_string(n);
  return out.empty() ? "-" : out;
}

json::object codes_json(const counts& m) {
  json::object o;
  for (const auto& [code, n] : m) o[code.empty() ? "?" : code] = n;
  return o;
}

double round_to(double v, double step) {
  return std::round(v / step) * step;
}

// The elements of `range` between `open` and `close`, comma-separated.
template <class Range, class Write>
void write_list(std::string& out, char open, char close, const Range& range, Write write) {
  out += open;
  bool first = true;
  for (const auto& e : range) {
    if (!first) out += ',';
    first = false;
    write(e);
  }
  out += close;
}

// JSON text as json::serialize writes it, but with numbers as people write them
// (3.3, 60, not 3.3000000000000003E0, 6E1).
void write_json(std::string& out, const json::value& v) {
  if (v.is_double()) {
    out += std::isfinite(v.get_double()) ? fmt("%.10g", v.get_double()) : std::string("null");
  } else if (v.is_array()) {
    write_list(out, '[', ']', v.get_array(), [&](const json::value& e) { write_json(out, e); });
  } else if (v.is_object()) {
    write_list(out, '{', '}', v.get_object(), [&](const json::key_value_pair& e) {
      out += json::serialize(json::string(e.key()));
      out += ':';
      write_json(out, e.value());
    });
  } else {
    out += json::serialize(v);
  }
}

// ---------------------------------------------------------------------------------
// What the clients measured, summed up.

// The fewest frames a client got in one whole second of the soak (the last,
// partial second left out).
std::uint32_t slowest_second(const client_stats& s, double seconds) {
  const auto whole = std::size_t(std::floor(seconds));
  if (whole == 0) return 0;
  std::uint32_t least = UINT32_MAX;
  for (std::size_t i = 0; i < whole; ++i)
    least = std::min(least, i < s.frames_by_second.size() ? s.frames_by_second[i] : 0u);
  return least;
}

// VmRSS at the sample nearest the middle of the soak; -1 without samples.
long long rss_halfway(const std::vector<memory_sample>& rss) {
  return rss.empty() ? -1 : rss[rss.size() / 2].rss;
}

// How fast VmRSS grew from the middle of the soak to its end, KiB a second: after
// the first half the server has warmed up, so growth here is what a longer run
// would keep adding.
double rss_growth_second_half(const std::vector<memory_sample>& rss) {
  if (rss.size() < 3) return 0;
  const auto& a = rss[rss.size() / 2];
  const auto& b = rss.back();
  return b.t > a.t ? double(b.rss - a.rss) / (b.t - a.t) : 0;
}

struct fps_summary {
  double mean = 0, min = 0, max = 0;
  std::uint32_t worst_second = 0;  // the fewest frames any client got in one second
};

fps_summary summarize_fps(const std::vector<const soak_client*>& group, double seconds) {
  fps_summary f;
  if (group.empty() || seconds <= 0) return f;
  double sum = 0;
  f.min = 1e9;
  f.worst_second = UINT32_MAX;
  for (const auto* c : group) {
    const double fps = double(c->stats().frames.frames) / seconds;
    sum += fps;
    f.min = std::min(f.min, fps);
    f.max = std::max(f.max, fps);
    f.worst_second = std::min(f.worst_second, slowest_second(c->stats(), seconds));
  }
  f.mean = sum / double(group.size());
  f.worst_second = f.worst_second == UINT32_MAX ? 0 : f.worst_second;
  return f;
}

// The op stream every client saw.
struct op_stream {
  std::optional<std::uint64_t> base;  // the op_seq of the welcomes
  bool same_base = true;
  std::uint64_t final_seq = 0;
  std::uint64_t total = 0;  // ops applied during the soak
  std::uint64_t gaps = 0;
  std::uint64_t mismatched = 0;  // clients that saw another count or last op_seq
};

// What the editors sent and got back.
struct edit_totals {
  std::uint64_t sent = 0, confirmed = 0, unanswered = 0, stray = 0, refused = 0;
  counts refusals, sent_by_op;
};

struct error_totals {
  std::uint64_t unexpected = 0;
  std::uint64_t closes = 0;  // clients that lost their connection or could not connect
  std::uint64_t notes = 0;   // protocol problems
  counts by_code;
};

// What the server logged at warning level and above.
struct log_summary {
  std::uint64_t warnings = 0, errors = 0;
  std::vector<std::string> lines;  // the first few
};

struct findings {
  std::vector<const soak_client*> walkers, editors;
  op_stream ops;
  edit_totals edits;
  error_totals errors;
  fps_summary walker_fps, editor_fps;
  frame_totals frames;
  log_summary log;
  double seconds = 1e-9;            // of the soak, never 0: the per-second figures divide by it
  std::vector<std::string> failed;  // the invariants that do not hold
};

// ---------------------------------------------------------------------------------
// The invariants.

// The same start and end, no gaps, the same count everywhere.
void check_ops(const client_list& clients, findings& f) {
  op_stream& ops = f.ops;
  for (const auto& c : clients) {
    const auto& s = c->stats();
    if (s.welcome_op_seq) {
      if (!ops.base) ops.base = s.welcome_op_seq;
      if (*s.welcome_op_seq != *ops.base) ops.same_base = false;
    }
    ops.final_seq = std::max(ops.final_seq, s.last_op_seq);
  }
  ops.total = ops.base ? ops.final_seq - *ops.base : 0;
  for (const auto& c : clients) {
    const auto& s = c->stats();
    ops.gaps += s.gaps;
    if (s.ops_seen != ops.total || s.last_op_seq != ops.final_seq) ++ops.mismatched;
  }
  if (!ops.same_base) f.failed.push_back("the clients' welcomes gave different op_seq");
  if (ops.gaps) f.failed.push_back(std::to_string(ops.gaps) + " gaps in the clients' op_seq streams");
  if (ops.mismatched)
    f.failed.push_back(std::to_string(ops.mismatched) + " clients saw another number of ops than " +
                       std::to_string(ops.total));
}

// Every edit answered; the confirmed ones are the ops everyone saw, and every
// client attributes them to the same editors, each editor its own count.
void check_edits(const client_list& clients, findings& f) {
  edit_totals& e = f.edits;
  for (const auto* c : f.editors) {
    const auto& s = c->stats();
    e.sent += s.edits_sent;
    e.confirmed += s.confirmed;
    e.unanswered += s.unanswered;
    e.stray += s.stray_answers;
    for (const auto& [k, n] : s.refusals) e.refusals[k] += n;
    for (const auto& [k, n] : s.sent_by_op) e.sent_by_op[k] += n;
  }
  for (const auto& [k, n] : e.refusals) e.refused += n;
  if (e.unanswered) f.failed.push_back(std::to_string(e.unanswered) + " edits got neither applied nor error");
  if (e.stray) f.failed.push_back(std::to_string(e.stray) + " applied ops answered no outstanding edit");
  if (e.confirmed != f.ops.total)
    f.failed.push_back("the editors had " + std::to_string(e.confirmed) +
                       " edits confirmed, the clients saw " + std::to_string(f.ops.total) + " ops");
  for (const auto& c : clients)
    for (const auto* editor : f.editors) {
      const auto& by = c->stats().ops_by_editor;
      const auto it = by.find(editor->client_id());
      const std::uint64_t n = it == by.end() ? 0 : it->second;
      if (n != editor->stats().confirmed) {
        f.failed.push_back(c->name() + " saw " + std::to_string(n) + " ops by " + editor->name() +
                           ", which had " + std::to_string(editor->stats().confirmed) + " confirmed");
        break;
      }
    }
}

// Errors, closes and protocol problems; frames at every client.
void check_errors(const client_list& clients, bool all_joined, findings& f) {
  error_totals& e = f.errors;
  for (const auto& c : clients) {
    const auto& s = c->stats();
    e.unexpected += s.unexpected_errors;
    for (const auto& [k, n] : s.errors) e.by_code[k] += n;
    e.notes += c->protocol_problems();
    if (!c->failure_text().empty()) ++e.closes;
  }
  if (e.unexpected) f.failed.push_back(std::to_string(e.unexpected) + " unexpected error messages");
  if (e.closes)
    f.failed.push_back(std::to_string(e.closes) + " clients lost their connection or could not connect");
  if (e.notes) f.failed.push_back(std::to_string(e.notes) + " frames or messages that break the protocol");
  for (const auto& c : clients)
    if (all_joined && c->stats().frames.frames == 0)
      f.failed.push_back(c->name() + " got no frame during the soak");
}

// The server: alive to the end, and it stops cleanly.
void check_server(server_process& server, findings& f) {
  const bool alive = server.running();
  if (!alive) f.failed.push_back("the server died during the soak (" + server.ended().value_or("?") + ")");
  server.stop();
  if (alive && !server.ended_cleanly())
    f.failed.push_back("the server did not stop cleanly on SIGTERM (" + server.ended().value_or("?") + ")");
}

void check_log(const std::string& path, findings& f) {
  std::ifstream in(path);
  for (std::string line; std::getline(in, line);) {
    const bool err =
        line.find("] [error] ") != std::string::npos || line.find("] [critical] ") != std::string::npos;
    const bool warn = line.find("] [warning] ") != std::string::npos;
    if (err) ++f.log.errors;
    if (warn) ++f.log.warnings;
    if ((err || warn) && f.log.lines.size() < 5) f.log.lines.push_back(line.substr(0, 200));
  }
  if (f.log.errors) f.failed.push_back(std::to_string(f.log.errors) + " error lines in the server's log");
}

findings check(const soak_result& r, const client_list& clients, server_process& server) {
  findings f;
  f.seconds = std::max(r.seconds, 1e-9);
  for (const auto& c : clients) {
    (c->role() == client_role::walker ? f.walkers : f.editors).push_back(c.get());
    f.frames += c->stats().frames;
  }
  if (!r.all_joined) f.failed.push_back(r.join_failure.empty() ? "not every client joined" : r.join_failure);
  check_ops(clients, f);
  check_edits(clients, f);
  check_errors(clients, r.all_joined, f);
  f.walker_fps = summarize_fps(f.walkers, r.seconds);
  f.editor_fps = summarize_fps(f.editors, r.seconds);
  check_server(server, f);
  check_log(server.log_path(), f);
  return f;
}

// ---------------------------------------------------------------------------------
// The text.

void print_table(const client_list& clients, double seconds) {
  std::printf("\n%-9s  %-6s  %7s  %6s  %8s  %8s  %5s  %6s  %6s  %9s  %-28s  %s\n", "client", "token",
              "frames", "fps", "worst 1s", "ops seen", "gaps", "inputs", "edits", "confirmed", "refused",
              "errors");
  for (const auto& c : clients) {
    const auto& s = c->stats();
    const bool ed = c->role() == client_role::editor;
    std::printf("%-9s  %-6s  %7llu  %6.1f  %8u  %8llu  %5llu  %6s  %6s  %9s  %-28s  %s\n", c->name().c_str(),
                c->editor_token() ? "editor" : "viewer", static_cast<unsigned long long>(s.frames.frames),
                seconds > 0 ? double(s.frames.frames) / seconds : 0.0, slowest_second(s, seconds),
                static_cast<unsigned long long>(s.ops_seen), static_cast<unsigned long long>(s.gaps),
                ed ? "-" : std::to_string(s.inputs_sent).c_str(),
                ed ? std::to_string(s.edits_sent).c_str() : "-",
                ed ? std::to_string(s.confirmed).c_str() : "-", ed ? codes(s.refusals).c_str() : "-",
                codes(s.errors).c_str());
  }
}

// The soak, the memory, the op stream and the edits.
void print_summary(const soak_setup& setup, const soak_result& r, const findings& f) {
  const auto& cfg = setup.cfg;
  std::printf("\nsoak: %.1f s, %zu walkers + %zu editors, view %dx%d %s q%d max_fps %d\n", r.seconds,
              f.walkers.size(), f.editors.size(), cfg.width, cfg.height, cfg.format.c_str(), cfg.quality,
              cfg.max_fps);
  std::printf(
      "server memory: VmHWM %s MiB at the end; VmRSS %s MiB at the end; VmRSS sampled each second (%zu "
      "samples): %s at the start, %s halfway, max %s, last %s MiB; growth over the second half %s KiB/s\n",
      mib(r.hwm_end).c_str(), mib(r.rss_end).c_str(), r.rss.size(), mib(r.rss_at_start).c_str(),
      mib(rss_halfway(r.rss)).c_str(), mib(r.rss_max).c_str(), mib(r.rss_last).c_str(),
      fmt("%.1f", rss_growth_second_half(r.rss)).c_str());
  const op_stream& ops = f.ops;
  std::printf("ops: %llu applied (%.1f/s); op_seq %llu..%llu; every client saw all of them in order: %s\n",
              static_cast<unsigned long long>(ops.total), double(ops.total) / f.seconds,
              static_cast<unsigned long long>(ops.base.value_or(0) + (ops.total ? 1 : 0)),
              static_cast<unsigned long long>(ops.final_seq),
              ops.gaps == 0 && ops.mismatched == 0 && ops.same_base ? "yes" : "NO");
  const edit_totals& e = f.edits;
  std::printf(
      "edits: %llu sent (%.1f/s), %llu confirmed, %llu refused (%s), %llu unanswered; sent by op: %s\n",
      static_cast<unsigned long long>(e.sent), double(e.sent) / f.seconds,
      static_cast<unsigned long long>(e.confirmed), static_cast<unsigned long long>(e.refused),
      codes(e.refusals).c_str(), static_cast<unsigned long long>(e.unanswered), codes(e.sent_by_op).c_str());
}

// The errors, the frame rates, the CPU and the end.
void print_health(const soak_result& r, const findings& f, const server_process& server) {
  const error_totals& e = f.errors;
  std::printf(
      "errors: %llu unexpected; every error by code: %s; lost connections %llu; protocol notes %llu; "
      "server log: %llu warnings, %llu errors\n",
      static_cast<unsigned long long>(e.unexpected), codes(e.by_code).c_str(),
      static_cast<unsigned long long>(e.closes), static_cast<unsigned long long>(e.notes),
      static_cast<unsigned long long>(f.log.warnings), static_cast<unsigned long long>(f.log.errors));
  std::printf(
      "fps: walkers mean %.1f, min %.1f, max %.1f (fewest frames in one second %u); editors mean %.1f, min "
      "%.1f\n",
      f.walker_fps.mean, f.walker_fps.min, f.walker_fps.max, f.walker_fps.worst_second, f.editor_fps.mean,
      f.editor_fps.min);
  std::printf(
      "cpu: server %s, bench %.0f%%, other %s (100%% = one core, %u cores); load average %.2f %.2f %.2f at "
      "the start, %.2f %.2f %.2f at the end\n",
      r.cpu.server < 0 ? "-" : fmt("%.0f%%", 100 * r.cpu.server).c_str(), 100 * r.cpu.bench,
      r.cpu.other < 0 ? "-" : fmt("%.0f%%", 100 * r.cpu.other).c_str(), std::thread::hardware_concurrency(),
      r.load_start[0], r.load_start[1], r.load_start[2], r.load_end[0], r.load_end[1], r.load_end[2]);
  std::printf("after the soak: %s in %.2f s; server %s\n",
              r.drained ? "every edit answered and every client up to date" : "NOT drained", r.drain_seconds,
              server.ended().value_or("?").c_str());
}

void print_notes(const client_list& clients, const findings& f, const std::string& log_path) {
  bool any_notes = false;
  for (const auto& c : clients) {
    if (c->notes().empty() && c->failure_text().empty()) continue;
    if (!any_notes) std::printf("\nnotes:\n");
    any_notes = true;
    if (!c->failure_text().empty())
      std::printf("  %s: FAILED %s\n", c->name().c_str(), c->failure_text().c_str());
    for (const auto& n : c->notes()) std::printf("  %s: %s\n", c->name().c_str(), n.c_str());
  }
  if (!f.log.lines.empty()) {
    std::printf("\nserver log (%s), first warnings and errors:\n", log_path.c_str());
    for (const auto& l : f.log.lines) std::printf("  | %s\n", l.c_str());
  }
  std::printf("\ninvariants: %s\n", f.failed.empty() ? "all hold" : "FAILED");
  for (const auto& failure : f.failed) std::printf("  FAILED %s\n", failure.c_str());
}

// ---------------------------------------------------------------------------------
// The JSON line.

json::object memory_json(const soak_result& r) {
  json::object mem{{"vm_hwm_kib", r.hwm_end},
                   {"vm_rss_end_kib", r.rss_end},
                   {"rss_start_kib", r.rss_at_start},
                   {"rss_max_kib", r.rss_max},
                   {"rss_last_kib", r.rss_last},
                   {"rss_halfway_kib", rss_halfway(r.rss)},
                   {"rss_growth_second_half_kib_per_s", round_to(rss_growth_second_half(r.rss), 0.1)}};
  json::array series;
  for (const auto& s : r.rss) series.emplace_back(s.rss);
  mem["rss_kib_each_second"] = std::move(series);
  return mem;
}

json::array clients_json(const client_list& clients, const soak_result& r, double seconds) {
  json::array per_client;
  for (const auto& c : clients) {
    const auto& s = c->stats();
    json::object pc{{"name", c->name()},
                    {"token", c->editor_token() ? "editor" : "viewer"},
                    {"frames", s.frames.frames},
                    {"fps", round_to(double(s.frames.frames) / seconds, 0.01)},
                    {"fewest_in_a_second", slowest_second(s, r.seconds)},
                    {"ops_seen", s.ops_seen},
                    {"gaps", s.gaps},
                    {"errors", codes_json(s.errors)}};
    if (c->role() == client_role::editor) {
      pc["edits_sent"] = s.edits_sent;
      pc["confirmed"] = s.confirmed;
      pc["refused"] = codes_json(s.refusals);
    } else {
      pc["inputs_sent"] = s.inputs_sent;
      pc["steered_back"] = s.steered_back;
    }
    per_client.emplace_back(std::move(pc));
  }
  return per_client;
}

// The op stream, the edits, the errors and the frame rates.
void add_findings_json(json::object& j, const findings& f) {
  const op_stream& ops = f.ops;
  j["ops"] = {{"applied", ops.total},
              {"per_s", round_to(double(ops.total) / f.seconds, 0.01)},
              {"first_op_seq", ops.base.value_or(0) + (ops.total ? 1 : 0)},
              {"last_op_seq", ops.final_seq},
              {"gaps", ops.gaps},
              {"clients_mismatched", ops.mismatched}};
  const edit_totals& e = f.edits;
  j["edits"] = {{"sent", e.sent},
                {"per_s", round_to(double(e.sent) / f.seconds, 0.01)},
                {"confirmed", e.confirmed},
                {"refused", codes_json(e.refusals)},
                {"unanswered", e.unanswered},
                {"sent_by_op", codes_json(e.sent_by_op)}};
  j["errors"] = {{"unexpected", f.errors.unexpected},     {"by_code", codes_json(f.errors.by_code)},
                 {"lost_connections", f.errors.closes},   {"protocol_notes", f.errors.notes},
                 {"server_log_warnings", f.log.warnings}, {"server_log_errors", f.log.errors}};
  j["fps"] = {{"walkers_mean", round_to(f.walker_fps.mean, 0.01)},
              {"walkers_min", round_to(f.walker_fps.min, 0.01)},
              {"walkers_max", round_to(f.walker_fps.max, 0.01)},
              {"walkers_fewest_in_a_second", f.walker_fps.worst_second},
              {"editors_mean", round_to(f.editor_fps.mean, 0.01)},
              {"editors_min", round_to(f.editor_fps.min, 0.01)}};
}

json::object report_json(const soak_setup& setup, const soak_result& r, const client_list& clients,
                         const findings& f, const server_process& server) {
  const auto& cfg = setup.cfg;
  json::object j;
  j["tool"] = "roomcast-soak";
  j["ok"] = f.failed.empty();
  j["seconds"] = round_to(r.seconds, 0.01);
  j["walkers"] = f.walkers.size();
  j["editors"] = f.editors.size();
  j["size"] = std::to_string(cfg.width) + "x" + std::to_string(cfg.height);
  j["format"] = cfg.format;
  j["quality"] = cfg.quality;
  j["max_fps"] = cfg.max_fps;
  j["edit_rate"] = cfg.edit_rate;
  j["level"] = setup.level;
  j["server"] = setup.binary;
  j["cores"] = std::thread::hardware_concurrency();
  j["load_start"] = json::array{r.load_start[0], r.load_start[1], r.load_start[2]};
  j["load_end"] = json::array{r.load_end[0], r.load_end[1], r.load_end[2]};
  j["memory"] = memory_json(r);
  add_findings_json(j, f);
  if (f.frames.frames) {
    j["render_ms"] = round_to(f.frames.render_ms(), 0.001);
    j["encode_ms"] = round_to(f.frames.encode_ms(), 0.001);
    j["kib_per_frame"] = round_to(f.frames.kib_per_frame(), 0.1);
  }
  j["cpu"] = {{"server", round_to(r.cpu.server, 0.01)},
              {"bench", round_to(r.cpu.bench, 0.01)},
              {"other", round_to(r.cpu.other, 0.01)}};
  j["server_exit"] = server.ended().value_or("");
  j["clients"] = clients_json(clients, r, f.seconds);
  json::array failures;
  for (const auto& failure : f.failed) failures.emplace_back(failure);
  j["failures"] = std::move(failures);
  return j;
}

}  // namespace

int report(const soak_setup& setup, const soak_result& r, const client_list& clients,
           server_process& server) {
  const findings f = check(r, clients, server);
  print_table(clients, r.seconds);
  print_summary(setup, r, f);
  print_health(r, f, server);
  print_notes(clients, f, server.log_path());
  std::string line;
  write_json(line, report_json(setup, r, clients, f, server));
  std::printf("\n%s\n", line.c_str());
  std::fflush(stdout);
  if (!setup.json_file.empty()) {
    std::ofstream out(setup.json_file, std::ios::app);
    out << line << "\n";
  }
  return f.failed.empty() ? 0 : 1;
}

}  // namespace roomcast::bench::soak
