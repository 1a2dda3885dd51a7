// roomcast-latency: input-to-frame latency and frame rate of a roomcast server as N
// WebSocket clients on this machine see them. A benchmark, not a test: it reports
// numbers, checks the frames it gets against protocol v1, and fails only when it
// cannot measure at all.
//
// Each client joins the session as an editor, asks for a view, then repeatedly sends
// one input message with a new "seq" and waits for the first frame whose header
// says that input was applied (bytes 8..11 >= seq). The time between the two is one
// latency sample. Every frame is acked at once, as a browser that draws instantly
// would. All clients run on one thread so the benchmark takes as little CPU from the
// server as it can: it never decodes a JPEG.
//
// --scenario edit measures a shared session instead: one editor moves a model
// continuously (an update_model edit every --edit-gap ms) while N viewers, joined
// with the viewer token, look at it. Each viewer times, per edit, the editor's send
// to the first frame that rendered after the viewer got the edit's "applied"; every
// client's frames per second are counted as well.

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <functional>
#include <memory>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include <CLI/CLI.hpp>

#include "bench/latency/latency_run.hpp"
#include "bench/support/bench_support.hpp"
#include "bench/support/server_process.hpp"
#include "bench/support/tool_options.hpp"

namespace roomcast::bench::latency {
namespace {

using namespace std::chrono_literals;

// ---------------------------------------------------------------------------------
// Options and the runs they ask for.

struct options {
  run_config cfg;  // --format, --quality, --max-fps and --model go straight here
  server_options server;
  std::string clients = "1,2,4,8";
  std::string sizes = "1280x720";
  bool clients_given = false;
  bool size_given = false;
  double seconds = 10;
  double warmup = 1;
  std::string input = "key";
  int gap_ms = 50;
  int min_gap_ms = 0;
  int timeout_ms = 2000;
  std::string url;
  std::string token;
  std::string session = "lobby";
  std::string csv;
  std::string scenario = "input";
  std::string viewers = "7";
  int edit_gap_ms = 33;
  std::string viewer_token;

  bool edit() const { return scenario == "edit"; }
};

// One run per size and count in `counts` (`clients` each, counted from `lo`), with
// `extra` clients more in each.
std::vector<run_plan> plan_of(const std::string& sizes, const std::string& counts, int lo, int hi, int extra,
                              const char* what) {
  std::vector<run_plan> plan;
  for (const auto& size : split(sizes, ',')) {
    const auto [w, h] = parse_size(size);
    for (const auto& n : split(counts, ',')) plan.push_back({extra + parse_int(n, lo, hi, what), w, h});
  }
  return plan;
}

std::vector<run_plan> make_plan(const options& o) {
  if (o.edit()) {
    // --scenario edit: one run per size and viewer count, each with one editor more.
    auto plan = plan_of(o.size_given ? o.sizes : "640x360", o.viewers, 0, 255, 1, "--viewers");
    if (plan.empty()) throw failure{"no runs: --viewers and --size must name at least one each"};
    return plan;
  }
  auto plan = plan_of(o.sizes, o.clients, 1, 256, 0, "--clients");
  // The second target is about four small views; measure it unless the
  // user chose the runs.
  if (!o.clients_given && !o.size_given) plan.push_back({4, 640, 360});
  if (plan.empty()) throw failure{"no runs: --clients and --size must name at least one each"};
  return plan;
}

input_kind parse_input(const std::string& s) {
  if (s == "key") return input_kind::key;
  if (s == "keys") return input_kind::keys;
  if (s == "look") return input_kind::look;
  if (s == "none") return input_kind::none;
  if (s == "press") return input_kind::press;
  throw failure{"--input: expected key, keys, look, press or none, got \"" + s + "\""};
}

// ---------------------------------------------------------------------------------
// Output.

std::string size_of(const run_plan& p) {
  return std::to_string(p.width) + "x" + std::to_string(p.height);
}

// A CPU figure as a percentage of one core, "-" when unknown.
std::string cpu_cell(double cores) {
  return cores < 0 ? "-" : fmt("%.0f%%", 100 * cores);
}

// The server's, the benchmark's and the other CPU as CSV fields.
std::string cpu_csv(const cpu_use& cpu) {
  return (cpu.server < 0 ? std::string() : fmt("%.2f", cpu.server)) + ',' + fmt("%.2f", cpu.bench) + ',' +
         (cpu.other < 0 ? std::string() : fmt("%.2f", cpu.other));
}

// An SSIM figure, "-" when no frame was compared.
std::string ssim_cell(std::size_t frames, double ssim) {
  return frames ? fmt("%.4f", ssim) : "-";
}

void print_input_header() {
  std::printf("%7s  %-9s  %7s  %7s  %7s  %7s  %8s  %7s  %9s  %9s  %9s  %7s  %9s  %8s  %8s  %7s  %9s  %9s\n",
              "clients", "size", "samples", "p50 ms", "p99 ms", "max ms", "fps mean", "fps min", "render ms",
              "encode ms", "KiB/frame", "Mbit/s", "SSIM mean", "SSIM min", "timeouts", "srv cpu", "bench cpu",
              "other cpu");
}

void print_input_row(const run_result& r) {
  std::printf(
      "%7d  %-9s  %7zu  %7.1f  %7.1f  %7.1f  %8.1f  %7.1f  %9.2f  %9.2f  %9.1f  %7.3f  %9s  %8s  %8llu  %7s  "
      "%8.0f%%  %9s\n",
      r.plan.clients, size_of(r.plan).c_str(), r.latency.samples, r.latency.p50, r.latency.p99, r.latency.max,
      r.fps_mean, r.fps_min, r.render_ms, r.encode_ms, r.kib_per_frame, r.mbit_s,
      ssim_cell(r.quality.frames, r.quality.ssim_mean).c_str(),
      ssim_cell(r.quality.frames, r.quality.ssim_min).c_str(), static_cast<unsigned long long>(r.timeouts),
      cpu_cell(r.cpu.server).c_str(), 100 * r.cpu.bench, cpu_cell(r.cpu.other).c_str());
}

const char* input_csv_header =
    "clients,width,height,input,seconds,samples,p50_ms,p99_ms,max_ms,fps_mean,fps_min,render_ms,encode_ms,"
    "kib_per_frame,timeouts,server_errors,server_cpu,bench_cpu,other_cpu,notes,failures,mbit_s,ssim_frames,"
    "ssim_mean,ssim_min,psnr_mean";

std::string input_csv_line(const run_result& r, const options& o) {
  std::ostringstream l;
  l << r.plan.clients << ',' << r.plan.width << ',' << r.plan.height << ',' << o.input << ','
    << fmt("%.2f", r.seconds) << ',' << r.latency.samples << ',' << fmt("%.2f", r.latency.p50) << ','
    << fmt("%.2f", r.latency.p99) << ',' << fmt("%.2f", r.latency.max) << ',' << fmt("%.2f", r.fps_mean)
    << ',' << fmt("%.2f", r.fps_min) << ',' << fmt("%.3f", r.render_ms) << ',' << fmt("%.3f", r.encode_ms)
    << ',' << fmt("%.1f", r.kib_per_frame) << ',' << r.timeouts << ',' << r.server_errors << ','
    << cpu_csv(r.cpu) << ',' << r.notes.size() << ',' << r.failures.size() << ',' << fmt("%.3f", r.mbit_s)
    << ',' << r.quality.frames << ',' << fmt("%.4f", r.quality.ssim_mean) << ','
    << fmt("%.4f", r.quality.ssim_min) << ',' << fmt("%.2f", r.quality.psnr_mean);
  return l.str();
}

void print_edit_header() {
  std::printf(
      "%7s  %-9s  %7s  %9s  %7s  %9s  %9s  %9s  %9s  %9s  %6s  %10s  %8s  %7s  %9s  %9s  %9s  %7s  %9s  "
      "%9s\n",
      "viewers", "size", "edits/s", "applied/s", "samples", "fresh p50", "fresh p99", "fresh max",
      "first p50", "first p99", "missed", "editor fps", "fps mean", "fps min", "render ms", "encode ms",
      "KiB/frame", "srv cpu", "bench cpu", "other cpu");
}

void print_edit_row(const run_result& r) {
  std::printf(
      "%7d  %-9s  %7.1f  %9.1f  %7zu  %9.1f  %9.1f  %9.1f  %9.1f  %9.1f  %6llu  %10.1f  %8.1f  %7.1f  %9.2f  "
      "%9.2f  %9.1f  %7s  %8.0f%%  %9s\n",
      r.plan.clients - 1, size_of(r.plan).c_str(), r.edits_sent_per_s, r.edits_applied_per_s,
      r.latency.samples, r.latency.p50, r.latency.p99, r.latency.max, r.first.p50, r.first.p99,
      static_cast<unsigned long long>(r.missed), r.editor_fps, r.fps_mean, r.fps_min, r.render_ms,
      r.encode_ms, r.kib_per_frame, cpu_cell(r.cpu.server).c_str(), 100 * r.cpu.bench,
      cpu_cell(r.cpu.other).c_str());
}

std::string viewer_fps_list(const run_result& r) {
  std::string out;
  for (double f : r.viewer_fps) out += (out.empty() ? "" : " ") + fmt("%.1f", f);
  return out;
}

const char* edit_csv_header =
    "scenario,viewers,width,height,seconds,edit_gap_ms,edits_per_s,applied_per_s,fresh_samples,fresh_p50_ms,"
    "fresh_p99_ms,fresh_max_ms,first_samples,first_p50_ms,first_p99_ms,missed,editor_fps,viewer_fps_mean,"
    "viewer_fps_min,viewer_fps,render_ms,encode_ms,kib_per_frame,server_errors,server_cpu,bench_cpu,"
    "other_cpu,notes,failures";

std::string edit_csv_line(const run_result& r, const options& o) {
  std::ostringstream l;
  l << "edit," << r.plan.clients - 1 << ',' << r.plan.width << ',' << r.plan.height << ','
    << fmt("%.2f", r.seconds) << ',' << o.edit_gap_ms << ',' << fmt("%.2f", r.edits_sent_per_s) << ','
    << fmt("%.2f", r.edits_applied_per_s) << ',' << r.latency.samples << ',' << fmt("%.2f", r.latency.p50)
    << ',' << fmt("%.2f", r.latency.p99) << ',' << fmt("%.2f", r.latency.max) << ',' << r.first.samples << ','
    << fmt("%.2f", r.first.p50) << ',' << fmt("%.2f", r.first.p99) << ',' << r.missed << ','
    << fmt("%.2f", r.editor_fps) << ',' << fmt("%.2f", r.fps_mean) << ',' << fmt("%.2f", r.fps_min) << ','
    << viewer_fps_list(r) << ',' << fmt("%.3f", r.render_ms) << ',' << fmt("%.3f", r.encode_ms) << ','
    << fmt("%.1f", r.kib_per_frame) << ',' << r.server_errors << ',' << cpu_csv(r.cpu) << ','
    << r.notes.size() << ',' << r.failures.size();
  return l.str();
}

// What tells the two scenarios' output apart.
struct scenario_output {
  void (*print_header)();
  void (*print_row)(const run_result&);
  const char* csv_header;
  std::string (*csv_line)(const run_result&, const options&);
  const char* notes_title;
  const char* counted;  // what the runs' client counts are of
  int extra_clients;    // clients of a run not counted so
};

const scenario_output input_output{
    print_input_header, print_input_row, input_csv_header, input_csv_line, "notes:", "clients", 0};
const scenario_output edit_output{print_edit_header,
                                  print_edit_row,
                                  edit_csv_header,
                                  edit_csv_line,
                                  "notes (client 0 is the editor):",
                                  "viewers",
                                  1};

std::string run_name(const run_plan& p, const scenario_output& out) {
  return std::to_string(p.clients - out.extra_clients) + " " + out.counted + " " + size_of(p);
}

// ---------------------------------------------------------------------------------
// The runs.

// Every run of `plan`, a table row each as it ends.
std::vector<run_result> run_all(const std::vector<run_plan>& plan, const run_config& cfg, const options& o,
                                server_process* server, const scenario_output& out) {
  out.print_header();
  std::vector<run_result> results;
  for (const auto& p : plan) {
    if (server && !server->running())
      throw failure{"the server exited; its output:\n" + server->tail_of_log()};
    results.push_back(run_once(p, cfg, o.warmup, o.seconds, server ? server->pid() : 0));
    out.print_row(results.back());
    std::fflush(stdout);
    // Let the server see the old connections go before the next run joins.
    std::this_thread::sleep_for(500ms);
  }
  return results;
}

void print_notes(const std::vector<run_result>& results, const scenario_output& out) {
  bool any_notes = false;
  for (const auto& r : results) {
    if (r.notes.empty() && r.failures.empty() && !r.server_errors) continue;
    if (!any_notes) std::printf("\n%s\n", out.notes_title);
    any_notes = true;
    std::printf("  %s:\n", run_name(r.plan, out).c_str());
    for (const auto& f : r.failures) std::printf("    FAILED %s\n", f.c_str());
    for (const auto& n : r.notes) std::printf("    %s\n", n.c_str());
  }
}

// The CSV lines, on stdout and appended to --csv; a file that does not start with
// this scenario's header (a new one, or one of the other scenario's lines) gets the
// header first.
void write_csv(const std::vector<run_result>& results, const options& o, const scenario_output& out) {
  std::printf("\n%s\n", out.csv_header);
  std::ofstream csv;
  if (!o.csv.empty()) {
    std::string first_line;
    if (std::ifstream in(o.csv); in) std::getline(in, first_line);
    csv.open(o.csv, std::ios::app);
    if (first_line != out.csv_header) csv << out.csv_header << "\n";
  }
  for (const auto& r : results) {
    std::printf("%s\n", out.csv_line(r, o).c_str());
    if (csv) csv << out.csv_line(r, o) << "\n";
  }
}

// The targets, checked against the runs that measured them.
void print_targets(const std::vector<run_result>& results) {
  std::printf("\ntargets (issue):\n");
  bool any = false;
  for (const auto& r : results) {
    if (r.plan.clients == 1 && r.plan.width == 1280 && r.plan.height == 720 && r.latency.samples) {
      std::printf("  1 client 1280x720: p50 %.1f ms <= 30: %s; p99 %.1f ms <= 60: %s\n", r.latency.p50,
                  r.latency.p50 <= 30 ? "yes" : "NO", r.latency.p99, r.latency.p99 <= 60 ? "yes" : "NO");
      any = true;
    }
    if (r.plan.clients == 4 && r.plan.width == 640 && r.plan.height == 360 && r.seconds > 0) {
      std::printf("  4 clients 640x360: slowest client %.1f fps >= 30: %s\n", r.fps_min,
                  r.fps_min >= 30 ? "yes" : "NO");
      any = true;
    }
  }
  if (!any) std::printf("  (no run of 1 client at 1280x720 or 4 clients at 640x360)\n");
}

// 0 when something was measured, 1 when nothing was or the server died.
int exit_code(bool measured, server_process* server) {
  if (server && !server->running()) {
    std::fprintf(stderr, "roomcast-latency: the server exited during the runs; its output:\n%s",
                 server->tail_of_log().c_str());
    return 1;
  }
  return measured ? 0 : 1;
}

// Where the runs go and what they do; `what` is the scenario's part.
void print_intro(const options& o, const run_config& cfg, const std::string& what) {
  std::printf(
      "ws://%s:%s%s session %s; %s; view %s q%d max_fps %d; %.0f s warm-up + %g s per run; %u cores\n\n",
      cfg.where.host.c_str(), cfg.where.port.c_str(), cfg.where.path.c_str(), cfg.where.session.c_str(),
      what.c_str(), cfg.format.c_str(), cfg.quality, cfg.max_fps, o.warmup, o.seconds,
      std::thread::hardware_concurrency());
}

int run_input_scenario(const options& o, const run_config& cfg, const std::vector<run_plan>& plan,
                       server_process* server) {
  print_intro(o, cfg,
              "input " + o.input + ", gap " + std::to_string(std::min(o.min_gap_ms, o.gap_ms)) + ".." +
                  std::to_string(o.gap_ms) + " ms" +
                  (cfg.mode.empty() ? std::string() : ", mode " + cfg.mode));
  const auto results = run_all(plan, cfg, o, server, input_output);
  print_notes(results, input_output);
  write_csv(results, o, input_output);
  print_targets(results);
  // With --input none nothing is timed: a run measured its seconds or nothing.
  const bool still = cfg.input == input_kind::none;
  return exit_code(std::any_of(results.begin(), results.end(),
                               [still](auto& r) {
                                 return still ? r.seconds > 0 && r.failures.empty() : r.latency.samples > 0;
                               }),
                   server);
}

int run_edit_scenario(const options& o, const run_config& cfg, const std::vector<run_plan>& plan,
                      server_process* server) {
  print_intro(o, cfg,
              "1 editor moving " +
                  (cfg.model.empty() ? std::string("the first non-shell model") : cfg.model) + " every " +
                  std::to_string(o.edit_gap_ms) + " ms, viewers with the viewer token");
  const auto results = run_all(plan, cfg, o, server, edit_output);
  std::printf("\nframes per second of each viewer:\n");
  for (const auto& r : results)
    std::printf("  %s (moving model %s): %s\n", run_name(r.plan, edit_output).c_str(), r.model.c_str(),
                viewer_fps_list(r).c_str());
  print_notes(results, edit_output);
  write_csv(results, o, edit_output);
  return exit_code(
      std::any_of(results.begin(), results.end(),
                  [](auto& r) { return r.editor_fps > 0 && (r.plan.clients == 1 || r.latency.samples > 0); }),
      server);
}

// ---------------------------------------------------------------------------------
// The command line.

void add_run_options(CLI::App& app, options& o) {
  app.add_option("--clients", o.clients, "comma-separated client counts (default 1,2,4,8)");
  app.add_option("--size", o.sizes, "comma-separated view sizes WxH (default 1280x720)");
  app.add_option("--seconds", o.seconds, "measured seconds per run (default 10)")
      ->check(CLI::Range(0.5, 3600.0));
  app.add_option("--warmup", o.warmup, "unmeasured seconds before each run (default 1)")
      ->check(CLI::Range(0.0, 60.0));
  app.add_option(
      "--input", o.input,
      "input message: key (KeyJ/KeyL held alternately), keys, look, press (KeyW, then KeyS, held "
      "until the frame that answers it), or none (a still camera: only frames and bytes are counted) "
      "(default key)");
  app.add_option("--gap", o.gap_ms, "max random pause in ms before the next input (default 50)")
      ->check(CLI::Range(0, 10000));
  app.add_option("--min-gap", o.min_gap_ms,
                 "least pause in ms before the next input (default 0); over 300 the view is still first, "
                 "and its sharper frame is sent")
      ->check(CLI::Range(0, 10000));
  app.add_option("--stream-log", o.cfg.stream_log,
                 "append the server's stream messages, with wall-clock ms, to this file");
  app.add_option("--mode", o.cfg.mode,
                 "--scenario input: every client walks (collides with the level) or flies (the free "
                 "camera) (default: the server's, walk)")
      ->check(CLI::IsMember({"walk", "fly"}));
  app.add_option("--timeout-ms", o.timeout_ms,
                 "an input unanswered this long counts as a timeout (default 2000)")
      ->check(CLI::Range(50, 60000));
  add_view_options(app, o.cfg);
  app.add_option("--ssim", o.cfg.ssim_every,
                 "--scenario input, 1 client: compare every Nth measured frame with a lossless render of the "
                 "level from the frame's camera (header version 2), after the run (default 0: off)")
      ->check(CLI::Range(0, 1000));
  app.add_option("--ssim-level", o.cfg.ssim_level,
                 "with --ssim: the level file the server serves (default: --levels/--level of the server "
                 "started here); only sprites that stand still give sound figures");
  app.add_option("--csv", o.csv, "also append the CSV lines to this file");
  app.add_option("--scenario", o.scenario,
                 "input: N editors each timing its own input (default); edit: 1 editor moving a model, "
                 "--viewers watching")
      ->check(CLI::IsMember({"input", "edit"}));
  app.add_option("--viewers", o.viewers, "--scenario edit: comma-separated viewer counts (default 7)");
  app.add_option("--edit-gap", o.edit_gap_ms, "--scenario edit: ms between the editor's edits (default 33)")
      ->check(CLI::Range(1, 10000));
  app.add_option("--model", o.cfg.model,
                 "--scenario edit: id of the model to move (default: the first whose pivot is not origin)");
}

void add_url_options(CLI::App& app, options& o) {
  app.add_option("--url", o.url, "use a running server: ws://127.0.0.1:PORT/ws (with --token)");
  app.add_option("--token", o.token, "editor token (with --url; for a started server, passed as --token)");
  app.add_option("--session", o.session, "session to join with --url (default lobby)");
  app.add_option("--viewer-token", o.viewer_token,
                 "--scenario edit with --url: the viewer token (a started server prints it)");
}

run_config make_config(const options& o) {
  run_config cfg = o.cfg;
  cfg.user_agent = "roomcast-latency";
  cfg.scenario = o.edit() ? scenario_kind::edit : scenario_kind::input;
  cfg.edit_gap = std::chrono::milliseconds(o.edit_gap_ms);
  cfg.input = parse_input(o.input);
  cfg.gap = std::chrono::milliseconds(o.gap_ms);
  cfg.min_gap = std::chrono::milliseconds(o.min_gap_ms);
  cfg.input_timeout = std::chrono::milliseconds(o.timeout_ms);
  if (cfg.ssim_every > 0) {
    cfg.frame_header = 2;
    if (o.edit()) throw failure{"--ssim measures --scenario input"};
    if (cfg.ssim_level.empty()) {
      if (!o.url.empty())
        throw failure{"--ssim with --url needs --ssim-level FILE, the level the server serves"};
      cfg.ssim_level = (std::filesystem::path(o.server.levels) / (o.server.level + ".json")).string();
    }
  }
  return cfg;
}

// The server at --url, or one started here; says which.
std::unique_ptr<server_process> connect_server(const options& o, run_config& cfg) {
  if (!o.url.empty()) {
    cfg.where = parse_ws_url(o.url);
    cfg.where.token = o.token;
    cfg.where.viewer_token = o.viewer_token;
    cfg.where.session = o.session;
    std::printf("roomcast-latency: server at %s\n", o.url.c_str());
    return nullptr;
  }
  std::vector<std::string> extra;
  if (!o.token.empty()) extra = {"--token", o.token};
  return start_server(o.server, "roomcast-latency", extra, "build it or pass --server PATH (or --url)",
                      cfg.where);
}

int measure(const options& o) {
  const std::vector<run_plan> plan = make_plan(o);
  // Another client's avatar may stand in client 0's view, and the render here has none.
  if (o.cfg.ssim_every > 0 && std::any_of(plan.begin(), plan.end(), [](auto& p) { return p.clients != 1; }))
    throw failure{"--ssim needs --clients 1: other clients' avatars would be in the frames"};
  run_config cfg = make_config(o);
  const std::unique_ptr<server_process> server = connect_server(o, cfg);
  if (!o.edit()) return run_input_scenario(o, cfg, plan, server.get());
  const bool viewers_wanted = std::any_of(plan.begin(), plan.end(), [](auto& p) { return p.clients > 1; });
  if (viewers_wanted && cfg.where.viewer_token.empty())
    throw failure{"--scenario edit needs the viewer token: the server printed no \"viewer link:\"" +
                  std::string(o.url.empty() ? "" : " (pass --viewer-token with --url)")};
  return run_edit_scenario(o, cfg, plan, server.get());
}

int run(int argc, char** argv) {
  options o;
  CLI::App app{"roomcast-latency: input-to-frame latency and frames per second of a roomcast server"};
  add_run_options(app, o);
  add_server_options(app, o.server, "roomcast-latency");
  add_url_options(app, o);
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    return app.exit(e);
  }
  o.clients_given = app.count("--clients") > 0;
  o.size_given = app.count("--size") > 0;
  return run_tool("roomcast-latency", [&] { return measure(o); });
}

}  // namespace
}  // namespace roomcast::bench::latency

int main(int argc, char** argv) {
  return roomcast::bench::latency::run(argc, argv);
}
